//! Exact, closed-form casts for the pairs that matter most: a ball (the stylus tip)
//! against the calibration sphere, and a capsule (a stem) against it. Both reduce to a
//! ray against the Minkowski sum: a sphere of the summed radii, or a capsule.

use crate::math::Vec3;

/// Where a ray first enters a shape.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RayEntry {
    /// Distance along the (unit) ray direction, metres; 0 when the origin is inside.
    pub distance: f64,
    /// Whether the origin was already inside (a penetration at the start).
    pub started_inside: bool,
}

/// First entry of the ray `origin + s·direction` (`direction` a unit vector, `s ≥ 0`)
/// into the ball of `radius` around `center`, or `None` when it misses.
///
/// Uses the cancellation-free root `s = c / (−b + √(b² − c))`, so the distance is exact
/// to rounding even for long rays.
#[inline]
pub fn ray_ball(origin: &Vec3, direction: &Vec3, center: &Vec3, radius: f64) -> Option<RayEntry> {
    let oc = origin - center;
    let c = oc.norm_squared() - radius * radius;
    if c <= 0.0 {
        return Some(RayEntry {
            distance: 0.0,
            started_inside: true,
        });
    }
    let b = oc.dot(direction);
    if b >= 0.0 {
        return None; // outside and moving away
    }
    let disc = b * b - c;
    if disc < 0.0 {
        return None;
    }
    Some(RayEntry {
        distance: c / (-b + disc.sqrt()),
        started_inside: false,
    })
}

/// Distance from `p` to the segment `a`–`b`.
#[inline]
pub fn point_segment_distance(p: &Vec3, a: &Vec3, b: &Vec3) -> f64 {
    let ab = b - a;
    let len2 = ab.norm_squared();
    let t = if len2 > 0.0 {
        ((p - a).dot(&ab) / len2).clamp(0.0, 1.0)
    } else {
        0.0
    };
    (p - (a + ab * t)).norm()
}

/// First entry of the ray into the capsule (segment `a`–`b`, `radius`): the earliest
/// entry into its cylinder part or either end ball.
#[inline]
pub fn ray_capsule(
    origin: &Vec3,
    direction: &Vec3,
    a: &Vec3,
    b: &Vec3,
    radius: f64,
) -> Option<RayEntry> {
    if point_segment_distance(origin, a, b) <= radius {
        return Some(RayEntry {
            distance: 0.0,
            started_inside: true,
        });
    }
    let mut best = f64::INFINITY;
    let ab = b - a;
    let baba = ab.norm_squared();
    let ao = origin - a;
    let bard = ab.dot(direction);
    let baoa = ab.dot(&ao);
    let k2 = baba - bard * bard; // baba·|direction ⟂ ab|²
    if k2 > 1e-14 * baba {
        let k1 = baba * direction.dot(&ao) - baoa * bard;
        let k0 = baba * ao.norm_squared() - baoa * baoa - radius * radius * baba;
        let h = k1 * k1 - k2 * k0;
        if h >= 0.0 && k1 < 0.0 {
            let t = k0 / (-k1 + h.sqrt());
            let y = baoa + t * bard;
            if t >= 0.0 && y > 0.0 && y < baba {
                best = t;
            }
        }
    }
    for end in [a, b] {
        if let Some(e) = ray_ball(origin, direction, end, radius) {
            best = best.min(e.distance);
        }
    }
    best.is_finite().then_some(RayEntry {
        distance: best,
        started_inside: false,
    })
}
