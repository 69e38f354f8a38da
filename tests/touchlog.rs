//! The touch-log CSV: columns, comments, radii, groups, and the writer.

use crate::util::cell::{CellSpec, cell};
use std::path::Path;
use tcpcal::math::{Vec3, mm};
use tcpcal::touchlog::{OrientationFormat, TouchKind, format_touch_log, parse_touch_log};

fn parse(text: &str) -> tcpcal::Result<tcpcal::touchlog::TouchLog> {
    parse_touch_log(text.as_bytes(), Path::new("test.csv"))
}

#[test]
fn groups_in_order_of_first_appearance_with_interleaved_rows() {
    let text = "stylus,group,kind,x_mm,y_mm,z_mm,a_deg,b_deg,c_deg\n\
        main,2,sphere,1,2,3,0,0,0\n\
        upper,1,sphere,4,5,6,0,0,0\n\
        main,1,sphere,7,8,9,0,0,0\n\
        main,2,sphere,10,11,12,0,0,0\n";
    let log = parse(text).unwrap();
    let labels: Vec<(String, String)> = log
        .groups
        .iter()
        .map(|g| (log.styli[g.stylus].name.clone(), g.label.clone()))
        .collect();
    assert_eq!(
        labels,
        [("main", "2"), ("upper", "1"), ("main", "1")].map(|(a, b)| (a.to_string(), b.to_string()))
    );
    let g = &log.groups[0];
    assert_eq!(g.len(), 2);
    assert_eq!(
        log.group_positions(g)[1],
        Vec3::new(mm(10.0), mm(11.0), mm(12.0))
    );
    assert_eq!(log.lines[g.start + 1], 5);
}

#[test]
fn radii_comment_all_and_per_stylus() {
    let text = "# sphere_radius_mm=12.5, ball_radius_mm=1.0, ball_radius_mm.upper=1.5\n\
        # a note\n\
        stylus,group,kind,x_mm,y_mm,z_mm,qw,qx,qy,qz\n\
        main,1,sphere,1,2,3,1,0,0,0\n\
        upper,1,point,1,2,3,1,0,0,0\n";
    let log = parse(text).unwrap();
    assert_eq!(log.sphere_radius, Some(mm(12.5)));
    assert_eq!(log.styli[0].ball_radius, Some(mm(1.0)));
    assert_eq!(log.styli[1].ball_radius, Some(mm(1.5)));
    assert_eq!(log.groups[1].kind, TouchKind::Point);
    assert_eq!(log.orientation_format, OrientationFormat::Quaternion);
    assert_eq!(log.comments, vec![" a note".to_string()]);
}

#[test]
fn truth_lines_are_read() {
    let text = "# truth: stylus=main tcp_mm=1,2,3\n# truth: sphere_center_mm=4,5,6\n\
        stylus,group,kind,x_mm,y_mm,z_mm,rotvec_x_rad,rotvec_y_rad,rotvec_z_rad\n\
        main,1,sphere,1,2,3,0,0,0\n";
    let log = parse(text).unwrap();
    assert_eq!(
        log.truth.tcp,
        vec![("main".to_string(), Vec3::new(mm(1.0), mm(2.0), mm(3.0)))]
    );
    assert_eq!(
        log.truth.sphere_center,
        Some(Vec3::new(mm(4.0), mm(5.0), mm(6.0)))
    );
}

#[test]
fn optional_columns_are_read() {
    let text = "stylus,group,kind,x_mm,y_mm,z_mm,a_deg,b_deg,c_deg,approach_x,approach_y,approach_z,stop_x_mm,stop_y_mm,stop_z_mm,j1_deg,j2_deg,j3_deg,j4_deg,j5_deg,j6_deg\n\
        main,1,sphere,1,2,3,0,0,0,0,0,-1,1,2,2.5,10,20,30,40,50,60\n";
    let log = parse(text).unwrap();
    assert_eq!(log.approach.as_ref().unwrap()[0], Vec3::new(0.0, 0.0, -1.0));
    assert_eq!(
        log.stop.as_ref().unwrap()[0],
        Vec3::new(mm(1.0), mm(2.0), mm(2.5))
    );
    assert!((log.joints.as_ref().unwrap()[0][5] - 60f64.to_radians()).abs() < 1e-15);
    let back = parse(&format_touch_log(&log)).unwrap();
    assert_eq!(
        back.joints.as_ref().unwrap()[0][2].to_degrees().round(),
        30.0
    );
}

#[test]
fn writer_round_trips_every_orientation_format() {
    let spec = CellSpec {
        styli: 2,
        noise_m: 1e-5,
        ..CellSpec::default()
    };
    for format in OrientationFormat::ALL {
        let mut log = cell(7, &spec).log;
        log.orientation_format = format;
        let text = format_touch_log(&log);
        let back = parse(&text).unwrap();
        assert_eq!(back.orientation_format, format);
        assert_eq!(back.len(), log.len());
        assert_eq!(back.groups.len(), log.groups.len());
        assert_eq!(
            back.sphere_radius.map(|r| (r * 1e9).round()),
            log.sphere_radius.map(|r| (r * 1e9).round())
        );
        for i in 0..log.len() {
            assert!((back.positions[i] - log.positions[i]).norm() < 1e-15);
            assert!(
                (back.rotations[i] - log.rotations[i]).norm() < 1e-13,
                "{format:?}"
            );
        }
    }
}
