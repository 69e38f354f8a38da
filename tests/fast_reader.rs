//! The touch-log reader's fast path (plain lines split in place, plain decimals parsed
//! without the general parser) reads exactly what the csv path reads, and leaves every
//! error to it. A quote in a data row sends a document down the csv path, so each
//! document is compared with itself with one field quoted.

use std::path::Path;
use tcpcal::touchlog::{parse_plain_decimal, parse_touch_log, read_touch_log};

/// The document with the stylus of its last `main` row quoted (`"main"`, the same field
/// to the csv reader): read by the general path.
fn quoted(doc: &str) -> String {
    let at = doc.rfind("main").expect("a data row of stylus main");
    format!("{}\"main\"{}", &doc[..at], &doc[at + 4..])
}

/// What a document reads as: the log's debug text, or the error's (file, line, column,
/// message).
fn read(doc: &str) -> String {
    match parse_touch_log(doc.as_bytes(), Path::new("t.csv")) {
        Ok(log) => format!("{log:?}"),
        Err(e) => format!("error: {e:?}"),
    }
}

fn assert_same(doc: &str) {
    let fast = read(doc);
    let general = read(&quoted(doc));
    assert_eq!(fast, general, "document:\n{doc}");
}

const HEADER: &str = "# sphere_radius_mm=12.5, ball_radius_mm=1\n\
    # truth: stylus=main tcp_mm=1,2,300\n\
    stylus,group,kind,x_mm,y_mm,z_mm,a_deg,b_deg,c_deg\n";

/// Rows with comments, blank and whitespace-only lines between them, interleaved groups,
/// locating rows and numbers the fast decimal path leaves to the general parser.
const ROWS: &str = "main,1,sphere,384.637196,907.820374,661.931410,0.000000000,20.000000000,180.000000000\n\
    main,1,sphere,383.291229,917.355772,658.224468,0.000000000,20.000000000,180.000000000\n\
    # a note between rows\n\
    \n\
    \x20 \x20\n\
    other,7,sphere,1e2,+2.5,.5,5.,-0.000,179.9999999999999999999\n\
    main,locate,locate,1,2,3,0,0,0\n\
    main,2, sphere ,-1.870,  -0.023 ,389.313,10,20,30\n\
    main,1,sphere,12345678901234567890,1,2,0.000000000,20.000000000,180.000000000\n\
    main,2,sphere,1,2,3,10,20,30";

#[test]
fn the_fast_path_reads_what_the_csv_path_reads() {
    let lf = format!("{HEADER}{ROWS}");
    assert_same(&lf);
    assert_same(&format!("{lf}\n"));
    assert_same(&format!("\u{FEFF}{lf}\n"));
    // Windows line ends.
    assert_same(&format!("{lf}\n").replace('\n', "\r\n"));
    // Semicolons and tabs, with decimal commas.
    let semicolons = format!("{HEADER}{ROWS}\n").replace(',', ";");
    assert_same(&semicolons);
    assert_same(&semicolons.replace(';', "\t"));
    let commas = "stylus;group;kind;x_mm;y_mm;z_mm;a_deg;b_deg;c_deg\n\
        main;1;sphere;12,5;1;2;0;0;0\nmain;1;sphere;1;2,25;3;0;0;0\n";
    assert_same(commas);
    // Optional columns, stations, a sequence number and a quaternion.
    let extras = "seq,station,stylus,group,kind,x_mm,y_mm,z_mm,qw,qx,qy,qz,approach_x,approach_y,approach_z,stop_x_mm,stop_y_mm,stop_z_mm,j1_deg,j2_deg,j3_deg,j4_deg,j5_deg,j6_deg\n\
        1,A,main,1,sphere,1,2,3,1,0,0,0,0,0,1,1,2,3.1,10,20,30,40,50,60\n\
        2,B,main,2,sphere,1,2,3,0,1,0,0,0,1,0,1,2,3.1,10,20,30,40,50,61\n\
        3,A,main,1,sphere,1,2,4,1,0,0,0,1,0,0,1,2,4.1,10,20,30,40,50,62\n";
    assert_same(extras);
    let long = (0..300)
        .map(|i| {
            format!(
                "main,{},sphere,{}.25,{},-{}.125,1,2,3\n",
                i / 5,
                i,
                i % 7,
                i
            )
        })
        .collect::<String>();
    assert_same(&format!("{HEADER}{long}"));
}

/// A log of a megabyte or more: read by the fast path in many pieces (one piece is a
/// quarter megabyte), in parallel; groups that run on across pieces, groups revisited
/// much later, two styli and two stations, angles that wrap at ±180°, comment, blank and
/// locating lines; and the same log with a bad row far into it.
#[test]
fn a_log_read_in_many_pieces_is_the_csv_paths_log() {
    let header = "# sphere_radius_mm=12.5, ball_radius_mm=1\n\
        station,stylus,group,kind,x_mm,y_mm,z_mm,a_deg,b_deg,c_deg\n";
    let mut rows = String::new();
    for i in 0..30_000u32 {
        let (stylus, station) = if i % 3 == 0 {
            ("upper", "B")
        } else {
            ("main", "A")
        };
        // Runs of 37 rows of one group, every eleventh row in a group of long ago.
        let group = if i % 11 == 0 { (i / 900) % 5 } else { i / 37 };
        let a = if i % 2 == 0 { 179.999999 } else { -179.999999 };
        rows.push_str(&format!(
            "{station},{stylus},{group},sphere,{}.{:03},{},{}.5,{a},{}.25,0\n",
            i % 400,
            i % 1000,
            (i * 7) % 300,
            i % 90,
            group % 60,
        ));
        if i % 1000 == 17 {
            rows.push_str("# a note\n\n");
        }
        if i % 2500 == 3 {
            rows.push_str("B,upper,locate,locate,1,2,3,0,0,0\n");
        }
    }
    let doc = format!("{header}{rows}");
    assert!(doc.len() > 1 << 20);
    assert!(read(&doc).starts_with("TouchLog"));
    assert_same(&doc);
    assert_same(&doc.replace('\n', "\r\n"));
    // Errors far into the log: the general path's message, line and column.
    let at = doc.len() * 3 / 4;
    let line_start = at + doc[at..].find('\n').unwrap() + 1;
    for bad in [
        "A,main,1,sphere,1,x,3,0,0,0\n",
        "B,main,1,sphere,1,2,3,0,0,0\n",
        "A,main,1,point,1,2,3,0,0,0\n",
    ] {
        let with_bad = format!("{}{bad}{}", &doc[..line_start], &doc[line_start..]);
        assert_same(&with_bad);
        assert!(read(&with_bad).starts_with("error"), "{bad}");
    }
}

/// A file of several read blocks (a block is 4 MB): read from the file block by block,
/// it is the log of its whole text, and a bad row in a late block gets the whole text's
/// message.
#[test]
fn a_file_read_in_blocks_is_its_whole_texts_log() {
    let mut doc = String::from(HEADER);
    let mut i = 0u32;
    while doc.len() < 9 << 20 {
        let note = if i % 5000 == 7 { "# a note\n\n" } else { "" };
        doc.push_str(&format!(
            "{note}main,{},sphere,{}.{:03},{},-{}.5,{},20,180\n",
            i / 5,
            i % 400,
            i % 1000,
            (i * 7) % 300,
            i % 90,
            i % 7
        ));
        i += 1;
    }
    let dir = crate::util::temp_dir("blocks");
    let path = dir.join("t.csv");
    let read_file = |doc: &str| {
        std::fs::write(&path, doc).unwrap();
        match read_touch_log(&path) {
            Ok(log) => format!("{log:?}"),
            Err(e) => format!("error: {e:?}"),
        }
    };
    let whole = |doc: &str| match parse_touch_log(doc.as_bytes(), &path) {
        Ok(log) => format!("{log:?}"),
        Err(e) => format!("error: {e:?}"),
    };
    assert!(whole(&doc).starts_with("TouchLog"));
    assert_eq!(read_file(&doc), whole(&doc));
    let at = doc.len() - 1000;
    let line_start = at + doc[at..].find('\n').unwrap() + 1;
    let bad = format!(
        "{}main,1,sphere,1,x,3,0,0,0\n{}",
        &doc[..line_start],
        &doc[line_start..]
    );
    let error = read_file(&bad);
    assert!(
        error.starts_with("error") && error.contains("y_mm"),
        "{error}"
    );
    assert_eq!(error, whole(&bad));
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn errors_are_the_general_paths_own() {
    let bad_rows = [
        "main,1,sphere,1,2,3,0,0\n",
        "main,1,sphere,1,2,3,0,0,0,0\n",
        "main,1,sphere,1,x,3,0,0,0\n",
        "main,1,sphere,1,2,,0,0,0\n",
        "main,1,sphere,1,2,inf,0,0,0\n",
        "main,1,sphere,12,5,3,0,0,0\n",
        "main,1,point,1,2,3,0,0,0\n",
        "main,1,probe,1,2,3,0,0,0\n",
        ",1,sphere,1,2,3,0,0,0\n",
        "main,,sphere,1,2,3,0,0,0\n",
        "main,1,sphere,1,2\r,3,0,0,0\n",
        "main,1,sphere,1,2,3,0,0,0\r\r\n",
        "# a comment with a lone \r carriage return\n",
    ];
    for bad in bad_rows {
        let doc = format!("{HEADER}main,1,sphere,1,2,3,0,0,0\n{bad}main,1,sphere,1,2,3,0,0,1\n");
        assert_same(&doc);
    }
    let error = read(&format!(
        "{HEADER}main,1,sphere,1,x,3,0,0,0\nmain,1,sphere,1,2,3,0,0,1\n"
    ));
    assert!(
        error.contains("line: 4") && error.contains("y_mm"),
        "{error}"
    );
}

#[test]
fn plain_decimals_parse_as_the_standard_parser() {
    let mut state: u64 = 0x9E37_79B9_7F4A_7C15;
    let mut next = || {
        state ^= state << 13;
        state ^= state >> 7;
        state ^= state << 17;
        state
    };
    let alphabet = b"0123456789.-+e";
    let mut answered = 0;
    for _ in 0..200_000 {
        let len = 1 + (next() % 22) as usize;
        let text: Vec<u8> = (0..len)
            .map(|i| {
                let r = next();
                // Mostly digits, a point now and then, a sign or an exponent rarely.
                let k = if i == 0 && r % 7 == 0 {
                    10 + (r % 3) as usize
                } else if r % 9 == 0 {
                    10
                } else if r % 101 == 0 {
                    13
                } else {
                    (r % 10) as usize
                };
                alphabet[k]
            })
            .collect();
        let s = std::str::from_utf8(&text).unwrap();
        if let Some(v) = parse_plain_decimal(&text) {
            answered += 1;
            assert_eq!(
                Some(v.to_bits()),
                s.parse::<f64>().ok().map(f64::to_bits),
                "{s}"
            );
        }
    }
    assert!(answered > 50_000, "{answered}");
    for s in [
        "-179.999999999",
        "245.113500",
        "0",
        "-0.000",
        "1.",
        ".5",
        "+3.25",
    ] {
        let v = parse_plain_decimal(s.as_bytes()).expect(s);
        assert_eq!(v.to_bits(), s.parse::<f64>().unwrap().to_bits(), "{s}");
    }
    for s in [
        "",
        ".",
        "-",
        "+",
        "1e3",
        "inf",
        "NaN",
        "1.2.3",
        "12,5",
        " 1",
        "1 ",
        "1-",
        "12345678901234567890",
    ] {
        assert_eq!(parse_plain_decimal(s.as_bytes()), None, "{s}");
    }
}
