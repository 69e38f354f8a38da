//! The touch-log CSV: columns, comments, radii, groups, and the writer; the file quirks of
//! real logs (delimiters, decimal commas, case, BOM, mapped and ignored columns).

use crate::util::cell::{CellSpec, cell};
use std::path::Path;
use tcpcal::Error;
use tcpcal::math::{Vec3, deg, mm, rot_z};
use tcpcal::touchlog::{
    OrientationFormat, ReadOptions, TouchKind, format_touch_log, parse_touch_log,
    parse_touch_log_with,
};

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

fn parse_with(text: &str, options: &ReadOptions) -> tcpcal::Result<tcpcal::touchlog::TouchLog> {
    parse_touch_log_with(text.as_bytes(), Path::new("test.csv"), options)
}

/// The `(line, column, message)` of a table error.
fn table_error(
    result: tcpcal::Result<tcpcal::touchlog::TouchLog>,
) -> (u64, Option<String>, String) {
    match result {
        Err(Error::Table {
            line,
            column,
            message,
            ..
        }) => (line, column, message),
        other => panic!("expected a table error, got {other:?}"),
    }
}

const ROW: &str = "main,1,sphere,1,2,3,10,20,30\n";
const HEADER: &str = "stylus,group,kind,x_mm,y_mm,z_mm,a_deg,b_deg,c_deg\n";

#[test]
fn header_errors_name_the_header_line_after_comment_lines() {
    // Regression (issue 11, item 9): reported as line 1.
    let comments = "# one\n# two\n#\n# sphere_radius_mm=12.5\n# five\n# six\n";
    let text = format!("{comments}stylus,group,kind,x_mm,y_mm,z_mm,a_deg,b_deg,c_deg,extra\n{ROW}");
    let (line, column, message) = table_error(parse(&text));
    assert_eq!((line, column.as_deref()), (7, Some("extra")), "{message}");
    // Also with an empty line before the header, and for a header without rows.
    assert_eq!(table_error(parse(&format!("{comments}\n{HEADER}"))).0, 8);
    // Rows after interleaved comments and empty lines keep their own lines.
    let text = format!("# a\n{HEADER}# b\n\n{ROW}# c\n# d\n{ROW}\n\n{ROW}");
    assert_eq!(parse(&text).unwrap().lines, vec![5, 8, 11]);
    let bad = format!("# a\n{HEADER}# b\n\nmain,1,sphere,1,2,x,10,20,30\n");
    assert_eq!(table_error(parse(&bad)).0, 5);
}

#[test]
fn header_names_in_any_case() {
    let text = format!("Stylus,GROUP,Kind,X_mm,Y_MM,z_mm,A_Deg,B_DEG,c_deg\n{ROW}");
    let log = parse(&text).unwrap();
    assert_eq!(log.positions[0], Vec3::new(mm(1.0), mm(2.0), mm(3.0)));
    let (_, column, message) = table_error(parse(
        "stylus,group,kind,x_mm,X_MM,y_mm,z_mm,a_deg,b_deg,c_deg\nmain,1,sphere,1,1,2,3,0,0,0\n",
    ));
    assert_eq!(column.as_deref(), Some("X_MM"));
    assert!(message.contains("duplicate column"), "{message}");
}

#[test]
fn semicolons_and_tabs_with_decimal_commas() {
    let want = Vec3::new(mm(1.5), mm(-2.25), mm(3.0));
    for d in [";", "\t"] {
        let text = format!(
            "stylus{d}group{d}kind{d}x_mm{d}y_mm{d}z_mm{d}a_deg{d}b_deg{d}c_deg\n\
             main{d}1{d}sphere{d}1,5{d}-2,25{d}3{d}10,5{d}0{d}0\n\
             main{d}1{d}sphere{d}1.5{d}-2.25{d}3.0{d}10.5{d}0{d}0\n"
        );
        let log = parse(&text).unwrap();
        assert_eq!(log.positions, vec![want, want], "{d:?}");
        assert_eq!(log.rotations[0], log.rotations[1]);
        // A thousands separator is not a decimal comma.
        let bad = text.replace("1,5", "1.000,5");
        let (line, column, message) = table_error(parse(&bad));
        assert_eq!((line, column.as_deref()), (2, Some("x_mm")));
        assert!(message.contains("thousands"), "{message}");
    }
}

#[test]
fn a_decimal_comma_with_comma_delimiters_is_ambiguous() {
    // Quoted: one field that is not a number.
    let (line, column, message) =
        table_error(parse(&format!("{HEADER}main,1,sphere,\"1,5\",2,3,0,0,0\n")));
    assert_eq!((line, column.as_deref()), (2, Some("x_mm")));
    assert!(message.contains("ambiguous"), "{message}");
    // Unquoted: too many fields.
    let (line, _, message) = table_error(parse(&format!("{HEADER}main,1,sphere,1,5,2,3,0,0,0\n")));
    assert_eq!(line, 2);
    assert!(
        message.contains("found 10") && message.contains("decimal comma"),
        "{message}"
    );
}

#[test]
fn a_header_read_as_one_column_gets_a_hint() {
    for header in [
        "\"stylus;group;kind;x_mm;y_mm;z_mm;a_deg;b_deg;c_deg\"",
        "\"stylus\tgroup\tkind\tx_mm\ty_mm\tz_mm\ta_deg\tb_deg\tc_deg\"",
    ] {
        let (line, _, message) = table_error(parse(&format!("# r\n{header}\nmain\n")));
        assert_eq!(line, 2);
        assert!(message.contains("read as one column"), "{message}");
        assert!(message.contains("must not be quoted"), "{message}");
    }
}

#[test]
fn positions_in_metres_and_rotation_vectors_in_degrees() {
    let text = "stylus,group,kind,x_m,y_m,z_m,rotvec_x_deg,rotvec_y_deg,rotvec_z_deg\n\
        main,1,sphere,0.5,-0.25,1.125,0,0,90\n";
    let log = parse(text).unwrap();
    assert_eq!(log.positions[0], Vec3::new(0.5, -0.25, 1.125));
    assert!((log.rotations[0] - rot_z(deg(90.0))).norm() < 1e-15);
    assert_eq!(log.orientation_format, OrientationFormat::RotationVectorDeg);
    let both = "stylus,group,kind,x_m,y_m,z_m,x_mm,y_mm,z_mm,a_deg,b_deg,c_deg\n\
        main,1,sphere,0.5,-0.25,1.125,1,2,3,0,0,0\n";
    assert!(table_error(parse(both)).2.contains("both millimetres"));
}

#[test]
fn columns_mapped_and_ignored() {
    let text = "Timestamp,Probe,Set,Type,PosX,PosY,PosZ,a_deg,b_deg,c_deg,Operator\n\
        12:00:01,main,1,sphere,1,2,3,0,0,0,jo\n";
    let options = ReadOptions {
        columns: [
            ("stylus", "probe"),
            ("group", "SET"),
            ("kind", "Type"),
            ("x_mm", "PosX"),
            ("y_mm", "PosY"),
            ("Z_MM", "PosZ"),
        ]
        .iter()
        .map(|(a, b)| (a.to_string(), b.to_string()))
        .collect(),
        ignore: vec!["timestamp".into(), "Operator".into()],
        ..ReadOptions::default()
    };
    let log = parse_with(text, &options).unwrap();
    assert_eq!(log.positions[0], Vec3::new(mm(1.0), mm(2.0), mm(3.0)));
    assert_eq!(log.styli[0].name, "main");
    // A value problem names the column as the file writes it.
    let bad = text.replace(",1,2,3,", ",1,x,3,");
    assert_eq!(
        table_error(parse_with(&bad, &options)).1.as_deref(),
        Some("PosY")
    );
    // An ignored or mapped column the header does not have is an error on the header line.
    let mut missing = options.clone();
    missing.ignore.push("time".into());
    let (line, column, _) = table_error(parse_with(text, &missing));
    assert_eq!((line, column.as_deref()), (1, Some("time")));
    let mut missing = options.clone();
    missing.columns.push(("j1_deg".into(), "Axis1".into()));
    assert_eq!(
        table_error(parse_with(text, &missing)).1.as_deref(),
        Some("Axis1")
    );
    // Mapping onto a column that is also in the file.
    let twice = ReadOptions {
        columns: vec![("x_mm".into(), "x".into())],
        ..ReadOptions::default()
    };
    let (_, column, message) = table_error(parse_with(
        "stylus,group,kind,x,x_mm,y_mm,z_mm,a_deg,b_deg,c_deg\nmain,1,sphere,1,1,2,3,0,0,0\n",
        &twice,
    ));
    assert_eq!(column.as_deref(), Some("x_mm"));
    assert!(message.contains("both read as `x_mm`"), "{message}");
}

#[test]
fn bad_column_options_are_usage_errors() {
    let usage = |options: ReadOptions| match parse_with(&format!("{HEADER}{ROW}"), &options) {
        Err(Error::Usage { flag, message }) => format!("{flag}: {message}"),
        other => panic!("expected a usage error, got {other:?}"),
    };
    let columns = |pairs: &[(&str, &str)]| ReadOptions {
        columns: pairs
            .iter()
            .map(|(a, b)| (a.to_string(), b.to_string()))
            .collect(),
        ..ReadOptions::default()
    };
    assert!(usage(columns(&[("x_millimetre", "X")])).contains("not a touch-log column"));
    assert!(usage(columns(&[("x_mm", "X"), ("X_MM", "Y")])).contains("already read from"));
    assert!(usage(columns(&[("x_mm", "X"), ("y_mm", "x")])).contains("already read as"));
    let mut both = columns(&[("x_mm", "X")]);
    both.ignore = vec!["x".into()];
    assert!(usage(both).contains("--ignore-columns"));
    for bad in ["x_mm", "=X", "x_mm=", " = "] {
        assert!(
            matches!(ReadOptions::parse_column(bad), Err(Error::Usage { .. })),
            "{bad}"
        );
    }
    assert_eq!(
        ReadOptions::parse_column(" x_mm = Pos X ").unwrap(),
        ("x_mm".to_string(), "Pos X".to_string())
    );
}

#[test]
fn a_byte_order_mark_does_not_hide_the_radius_comment() {
    let text = format!("\u{FEFF}# sphere_radius_mm=12.5, ball_radius_mm=1\n{HEADER}{ROW}");
    let log = parse(&text).unwrap();
    assert_eq!(log.sphere_radius, Some(mm(12.5)));
    assert_eq!(log.styli[0].ball_radius, Some(mm(1.0)));
    // And before a header without comments.
    assert_eq!(parse(&format!("\u{FEFF}{HEADER}{ROW}")).unwrap().len(), 1);
}

#[test]
fn radius_comments_with_spaces_any_case_and_diameters() {
    for comment in [
        "# sphere_radius_mm = 12.5 , ball_radius_mm = 1.0",
        "# Sphere_Radius_MM=12.5; BALL_RADIUS_MM=1.0",
        "#sphere_diameter_mm=25\tball_diameter_mm=2",
        "# SPHERE_DIAMETER_MM = 25, ball_radius_mm.main = 1",
    ] {
        let log = parse(&format!("{comment}\n{HEADER}{ROW}")).unwrap();
        assert_eq!(log.sphere_radius, Some(mm(12.5)), "{comment}");
        assert_eq!(log.styli[0].ball_radius, Some(mm(1.0)), "{comment}");
    }
    // A stylus name keeps its case.
    let text = format!("# ball_radius_mm.Main=1\n{HEADER}{ROW}");
    let (line, _, message) = table_error(parse(&text));
    assert_eq!(line, 1);
    assert!(message.contains("stylus `Main`"), "{message}");
}

#[test]
fn unknown_radius_keys_are_errors_naming_the_line() {
    for (comment, needle) in [
        ("# sphere_radius=12.7", "unknown key `sphere_radius`"),
        ("# Radius = 12.7", "unknown key `Radius`"),
        (
            "# sphere_radius_mm=12.5, ball_radius=1",
            "unknown key `ball_radius`",
        ),
        ("# sphere_radius_mm=12,5", "not KEY=VALUE"),
        ("# sphere_radius_mm=12.5 mm", "not KEY=VALUE"),
    ] {
        let text = format!("# a note\n{comment}\n{HEADER}{ROW}");
        let (line, _, message) = table_error(parse(&text));
        assert_eq!(line, 2, "{comment}");
        assert!(message.contains(needle), "{comment}: {message}");
    }
    // Free text without a radius key stays a comment.
    let log = parse(&format!("# operator=jo, probe cleaned\n{HEADER}{ROW}")).unwrap();
    assert_eq!(
        log.comments,
        vec![" operator=jo, probe cleaned".to_string()]
    );
}

#[test]
fn a_radius_given_twice_must_agree() {
    for (comments, line) in [
        ("# sphere_radius_mm=12.5, sphere_radius_mm=12.7", 1),
        (
            "# sphere_radius_mm=12.5\n# note\n# sphere_radius_mm=12.7",
            3,
        ),
        ("# sphere_radius_mm=12.5\n# sphere_diameter_mm=25.4", 2),
        ("# ball_radius_mm.main=1\n# Ball_Radius_mm.main=1.5", 2),
    ] {
        let (got, _, message) = table_error(parse(&format!("{comments}\n{HEADER}{ROW}")));
        assert_eq!(got, line, "{comments}");
        assert!(message.contains("state each radius once"), "{message}");
    }
    // The same value twice, or a radius and its diameter, agree.
    let log = parse(&format!(
        "# sphere_radius_mm=12.7, ball_radius_mm=1\n# sphere_diameter_mm=25.4, sphere_radius_mm=12.7\n{HEADER}{ROW}"
    ))
    .unwrap();
    assert_eq!(log.sphere_radius, Some(mm(12.7)));
}

/// A simulated log's truth names the effective TCP and, where the robot's error moved it,
/// the tool file's; both survive a write and a read.
#[test]
fn truth_lines_carry_the_effective_and_the_tool_file_tcp() {
    let text = "# truth: stylus=main tcp_mm=1,2,3.5 tool_file_tcp_mm=1,2,3\n# sphere_radius_mm=12.5, ball_radius_mm=1.0\nstylus,group,kind,x_mm,y_mm,z_mm,a_deg,b_deg,c_deg\nmain,1,point,0,0,0,0,0,0\n";
    let log =
        tcpcal::touchlog::parse_touch_log(text.as_bytes(), std::path::Path::new("t.csv")).unwrap();
    assert_eq!(log.truth.tcp[0].1, tcpcal::math::vec_mm(1.0, 2.0, 3.5));
    assert_eq!(
        log.truth.tool_file_tcp[0].1,
        tcpcal::math::vec_mm(1.0, 2.0, 3.0)
    );
    let written = tcpcal::touchlog::format_touch_log(&log);
    assert!(
        written.contains("# truth: stylus=main tcp_mm=1,2,3.5 tool_file_tcp_mm=1,2,3"),
        "{written}"
    );
}

#[test]
fn a_seq_column_is_checked_and_ignored_by_calibration() {
    let with = "seq,stylus,group,kind,x_mm,y_mm,z_mm,a_deg,b_deg,c_deg\n\
        7,main,1,sphere,1,2,3,10,20,30\n";
    let without = format!("{HEADER}{ROW}");
    let a = parse(with).unwrap();
    let b = parse(&without).unwrap();
    assert_eq!(a.positions, b.positions);
    assert_eq!(a.rotations, b.rotations);
    let bad = "seq,stylus,group,kind,x_mm,y_mm,z_mm,a_deg,b_deg,c_deg\n\
        -1,main,1,sphere,1,2,3,10,20,30\n";
    let (line, column, message) = table_error(parse(bad));
    assert_eq!(line, 2);
    assert_eq!(column.as_deref(), Some("seq"));
    assert!(message.contains("sequence number"), "{message}");
}

#[test]
fn joints_in_radians_read_as_the_same_joints_in_degrees() {
    let rad = "stylus,group,kind,x_mm,y_mm,z_mm,a_deg,b_deg,c_deg,j1_rad,j2_rad,j3_rad,j4_rad,j5_rad,j6_rad\n\
        main,1,sphere,1,2,3,0,0,0,0.5,-1,1.5,0,0.25,3\n";
    let d = |r: f64| r.to_degrees();
    let degrees = format!(
        "stylus,group,kind,x_mm,y_mm,z_mm,a_deg,b_deg,c_deg,j1_deg,j2_deg,j3_deg,j4_deg,j5_deg,j6_deg\n\
        main,1,sphere,1,2,3,0,0,0,{},{},{},0,{},{}\n",
        d(0.5),
        d(-1.0),
        d(1.5),
        d(0.25),
        d(3.0)
    );
    let a = parse(rad).unwrap().joints.unwrap()[0];
    let b = parse(&degrees).unwrap().joints.unwrap()[0];
    for (x, y) in a.iter().zip(&b) {
        assert!((x - y).abs() < 1e-14, "{a:?} {b:?}");
    }
    assert_eq!(a[5], 3.0);
    let both = "stylus,group,kind,x_mm,y_mm,z_mm,a_deg,b_deg,c_deg,j1_rad,j2_rad,j3_rad,j4_rad,j5_rad,j6_rad,j1_deg,j2_deg,j3_deg,j4_deg,j5_deg,j6_deg\n";
    let (_, column, message) = table_error(parse(both));
    assert_eq!(column.as_deref(), Some("j1_rad"));
    assert!(message.contains("two joint sets"), "{message}");
}

#[test]
fn locating_touches_are_checked_and_set_aside() {
    let with =
        format!("{HEADER}main,locate,locate,9,9,9,0,0,0\nmain,locate,locate,8,9,9,0,0,0\n{ROW}");
    let a = parse(&with).unwrap();
    let b = parse(&format!("{HEADER}{ROW}")).unwrap();
    assert_eq!(a.positions, b.positions);
    assert_eq!(a.groups.len(), 1);
    assert_eq!(a.lines, vec![4]);
    let bad = format!("{HEADER}main,locate,locate,9,x,9,0,0,0\n{ROW}");
    let (line, column, _) = table_error(parse(&bad));
    assert_eq!((line, column.as_deref()), (2, Some("y_mm")));
}
