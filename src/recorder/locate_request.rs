//! The answer to a `# locate:` request of the run being recorded (protocol v1, step 4):
//! the rows of `kind=locate` received so far, fitted by the project's one locating fit,
//! [`crate::program::locate::located_center`] (the simulator's too).

use super::progress::Output;
use super::recording::{Action, Recording, item, three};
use crate::error::Result;
use crate::math::{Mat3, Vec3, mm, nearest_rotation, to_mm};
use crate::program::locate::located_center;

impl Recording {
    /// Answers `# locate: stylus=NAME tcp_mm=X,Y,Z nominal_mm=X,Y,Z max_shift_mm=M`.
    pub(super) fn locate(&mut self, request: &str, out: &Output) -> Result<Action> {
        let refuse = |why: String| {
            out.warn(&format!("locate refused, answered (0): {why}"));
            Ok(Action::Reply("(0)".into()))
        };
        let Some(stylus) = item(request, "stylus") else {
            return refuse(format!("`# locate:{request}` names no stylus="));
        };
        if let Some(reply) = self.located.get(stylus) {
            out.event(&format!(
                "locate stylus `{stylus}` asked again: answered the same {reply}"
            ));
            return Ok(Action::Reply(reply.clone()));
        }
        let radii = self.radii.clone();
        self.tracker.complete_current(&|s| radii.of(s), out);
        let parsed = (
            item(request, "tcp_mm").and_then(three),
            item(request, "nominal_mm").and_then(three),
            item(request, "max_shift_mm").and_then(|m| m.parse::<f64>().ok()),
        );
        let (Some(tcp), Some(nominal), Some(max_shift)) = parsed else {
            return refuse(format!(
                "`# locate:{request}`: expected stylus=NAME tcp_mm=X,Y,Z nominal_mm=X,Y,Z max_shift_mm=M"
            ));
        };
        let Some(radius) = self.radii.of(stylus) else {
            return refuse(format!(
                "no sphere or ball radius of stylus `{stylus}` in the comment lines"
            ));
        };
        let touches = self.locate_touches.get(stylus).cloned().unwrap_or_default();
        if touches.is_empty() {
            return refuse(format!("no `locate` rows of stylus `{stylus}`"));
        }
        let positions: Vec<Vec3> = touches.iter().map(|t| t.0).collect();
        let rotation = nearest_rotation(&touches.iter().map(|t| t.1).sum::<Mat3>());
        let tcp = tcp.map(mm);
        let located = match located_center(&positions, &rotation, &tcp, radius) {
            Ok(l) => l,
            Err(e) => return refuse(format!("the locating fit of stylus `{stylus}` failed: {e}")),
        };
        let shift = (located.center - nominal.map(mm)).norm();
        if shift.is_nan() || !max_shift.is_finite() || shift > mm(max_shift) {
            return refuse(format!(
                "the located centre of stylus `{stylus}` is {:.3} mm from the nominal, more than max_shift_mm={max_shift}",
                to_mm(shift)
            ));
        }
        let unit = self.header.as_ref().map(|h| h.unit).unwrap_or_default();
        let c = located.center / unit.metres();
        let reply = format!("({},{},{})", c.x, c.y, c.z);
        let free = located.free.map_or("no free-radius fit".into(), |f| {
            format!(
                "free-radius fit radius {:.4} mm (fixed {:.4} mm), rms {:.4} mm",
                to_mm(f.radius),
                to_mm(radius),
                to_mm(f.rms)
            )
        });
        out.event(&format!(
            "located the sphere with stylus `{stylus}` ({} touches): {reply}, {:.4} mm from the nominal; fixed-radius rms {:.4} mm; {free}",
            positions.len(),
            to_mm(shift),
            to_mm(located.rms)
        ));
        let note = format!(
            "# located: stylus={stylus} center_mm={},{},{} reply={reply}",
            to_mm(located.center.x),
            to_mm(located.center.y),
            to_mm(located.center.z)
        );
        self.append(&note)?;
        self.comments.push(note);
        self.located.insert(stylus.to_string(), reply.clone());
        Ok(Action::Reply(reply))
    }
}
