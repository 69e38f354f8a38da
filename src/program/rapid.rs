//! The RAPID generator (ABB): millimetres, quaternions `q1..q4`, `confdata` on every
//! robtarget and a `jointtarget` at every group start. The trigger is caught by
//! `SearchL \Stop` (the position at the input's edge in `pFound`) and its joints by
//! `CalcJointT(pFound, tool0 \WObj:=wobj0)` (not `CJointT()`, which reads the joints
//! after the stop). Transport: a CSV file on the controller (`Open "HOME:…"`, no option
//! needed; the file is directly a touch log) or socket messaging (the PC Interface /
//! Socket Messaging option), which keeps every captured row and sends all again after a
//! reconnect.

use super::units::{Target, abb_confdata, join, num};
use super::{ProgramSpec, Transport};
use crate::math::to_mm;
use crate::robot::{ArmConfiguration, Joints, Pose};
use std::fmt::Write as _;

/// The operator's checklist of an ABB program.
const CHECKLIST: &[&str] = &[
    "tProbe's load data (mass, centre of gravity) below: the program moves with tProbe, whose tframe is the flange (every pose is a flange pose).",
    "Speed override: first run in manual reduced speed with a hand on the enabling device; the calibration run at 100 % (the approach speed is the scenario's only at 100 %).",
    "SPHERE_CENTER below: the sphere's position in wobj0 (moving it more than MAX_SHIFT needs a new program).",
    "PROBE_SIGNAL below: the digital input the probe is wired to.",
    "The first group's confdata against the pendant's display at its joint target (ConfL \\On stops a move whose configuration differs).",
];

/// A robtarget literal of a flange pose.
pub fn robtarget(pose: &Pose, configuration: &ArmConfiguration, joints: &Joints) -> String {
    let p = Target::Rapid.position(&pose.translation);
    let q = Target::Rapid.orientation(&pose.rotation);
    let cf = abb_confdata(configuration, joints);
    format!(
        "[[{}],[{}],[{},{},{},{}],[9E+09,9E+09,9E+09,9E+09,9E+09,9E+09]]",
        join(&p, ","),
        join(&q, ","),
        cf[0],
        cf[1],
        cf[2],
        cf[3]
    )
}

/// A jointtarget literal of joints (radians).
pub fn jointtarget(joints: &Joints) -> String {
    format!(
        "[[{}],[9E+09,9E+09,9E+09,9E+09,9E+09,9E+09]]",
        join(&Target::Rapid.joints(joints), ",")
    )
}

/// The module text (`NAME.mod`).
pub fn generate(spec: &ProgramSpec, name: &str) -> String {
    let plan = &spec.plan;
    let socket = spec.transport == Transport::Socket;
    let n = plan.touch_count();
    let c = Target::Rapid.position(&plan.sphere_center);
    let mut out = String::new();
    let _ = writeln!(out, "MODULE {name}");
    for line in spec.header_lines(CHECKLIST) {
        let _ = writeln!(out, "  ! {line}");
    }
    out.push_str("  ! Numbers: RAPID num is 32-bit (about 7 digits); positions are written with 6 decimals (mm),\n");
    out.push_str("  ! quaternions with 9, joints with 6 (degrees).\n");
    out.push_str("  ! ===== Parameters: check every one before running =====\n");
    out.push_str("  CONST string PROBE_SIGNAL := \"diProbe\";\n");
    out.push_str(
        "  PERS tooldata tProbe := [TRUE,[[0,0,0],[1,0,0,0]],[0.5,[0,0,50],[1,0,0,0],0,0,0]];\n",
    );
    let _ = writeln!(out, "  CONST pos SPHERE_CENTER := [{}];", join(&c, ","));
    let _ = writeln!(
        out,
        "  CONST speeddata vSearch := [{},500,5000,1000];",
        num(to_mm(plan.approach_speed))
    );
    out.push_str("  CONST speeddata vMove := [50,500,5000,1000];\n");
    let _ = writeln!(
        out,
        "  CONST num RETRACT_MM := {};",
        num(to_mm(plan.retract))
    );
    let _ = writeln!(
        out,
        "  CONST num MAX_SHIFT := {};",
        num(to_mm(spec.max_shift))
    );
    if socket {
        let _ = writeln!(out, "  CONST string HOST := \"{}\";", spec.host);
        let _ = writeln!(out, "  CONST num PORT := {};", spec.port);
    } else {
        let _ = writeln!(
            out,
            "  CONST string LOG_FILE := \"tcpcal_{}.csv\";",
            spec.run_id
        );
    }
    out.push_str("  ! ===== End of parameters =====\n");
    let _ = writeln!(out, "  CONST pos PLANNED_CENTER := [{}];", join(&c, ","));
    out.push_str("  VAR signaldi sdiProbe;\n  VAR pos shift := [0,0,0];\n");
    let _ = writeln!(out, "  VAR robtarget capt_p{{{n}}};");
    let _ = writeln!(out, "  VAR jointtarget capt_j{{{n}}};");
    out.push_str("  VAR num sent := 0;\n");
    if socket {
        out.push_str("  VAR socketdev sock;\n");
        let styli = spec.styli.len().max(1);
        let _ = writeln!(out, "  VAR pos located{{{styli}}};");
        let _ = writeln!(out, "  VAR bool located_done{{{styli}}};");
    } else {
        out.push_str("  VAR iodev logfile;\n");
    }
    for (seq, g, m) in spec.touches() {
        let group = &plan.groups[g];
        let mv = &group.moves[m];
        let _ = writeln!(
            out,
            "  CONST robtarget pT_{seq} := {};",
            robtarget(&mv.start, &group.configuration, &mv.joints)
        );
        if m == 0 {
            let _ = writeln!(
                out,
                "  CONST jointtarget jG_{seq} := {};",
                jointtarget(&mv.joints)
            );
        }
    }
    out.push_str(
        "\n  PROC main()\n    AliasIO PROBE_SIGNAL, sdiProbe;\n    ConfL \\On;\n    ConfJ \\On;\n",
    );
    out.push_str("    shift := SPHERE_CENTER - PLANNED_CENTER;\n");
    out.push_str("    IF VectMagn(shift) > MAX_SHIFT THEN\n      ErrWrite \"tcpcal\", \"SPHERE_CENTER moved more than MAX_SHIFT: generate the program again\";\n      Stop;\n    ENDIF\n");
    if socket {
        out.push_str("    Connect;\n");
    } else {
        out.push_str("    Open \"HOME:\" \\File:=LOG_FILE, logfile \\Write;\n    SendPreamble;\n");
    }
    let mut seq = 0;
    for group in &plan.groups {
        let _ = writeln!(
            out,
            "    ! stylus `{}`, group {} ({}): configuration {}",
            group.stylus,
            group.label,
            if group.locate { "locate" } else { "sphere" },
            group.configuration.describe()
        );
        let _ = writeln!(out, "    GroupStart jG_{}, pT_{};", seq + 1, seq + 1);
        for m in &group.moves {
            seq += 1;
            let d = [m.direction.x, m.direction.y, m.direction.z];
            let _ = writeln!(
                out,
                "    Touch {seq}, pT_{seq}, {}, {};",
                join(&d, ", "),
                num(to_mm(m.search))
            );
        }
        if group.locate {
            let slot = spec
                .styli
                .iter()
                .position(|s| s.name == group.stylus)
                .unwrap_or(0)
                + 1;
            let _ = writeln!(out, "    AskLocate {slot}, TRUE;");
        }
    }
    out.push_str("    SendLine \"# end\";\n");
    if socket {
        out.push_str("    SocketClose sock;\n");
    } else {
        out.push_str("    Close logfile;\n");
    }
    out.push_str("    TPWrite \"tcpcal: all touches recorded\";\n  ENDPROC\n");
    out.push_str(RAPID_COMMON);
    preamble_proc(spec, &mut out);
    row_label_func(spec, &mut out);
    if socket {
        socket_procs(spec, &mut out);
    } else {
        out.push_str("\n  PROC SendLine(string text)\n    Write logfile, text;\n  ENDPROC\n");
        out.push_str(
            "\n  PROC SendPart(string text)\n    Write logfile, text \\NoNewLine;\n  ENDPROC\n",
        );
        out.push_str("\n  PROC AskLocate(num k, bool first)\n    ErrWrite \"tcpcal\", \"locating needs the socket transport\";\n    Stop;\n  ENDPROC\n");
    }
    out.push_str("ENDMODULE\n");
    out
}

/// The procedures of every RAPID program.
const RAPID_COMMON: &str = r##"
  FUNC robtarget Shifted(robtarget p)
    RETURN Offs(p, shift.x, shift.y, shift.z);
  ENDFUNC

  PROC GroupStart(jointtarget j, robtarget p)
    IF VectMagn(shift) = 0 THEN
      MoveAbsJ j, vMove, fine, tProbe \WObj:=wobj0;
    ELSE
      MoveJ Shifted(p), vMove, fine, tProbe \WObj:=wobj0;
    ENDIF
  ENDPROC

  PROC Touch(num seq, robtarget p, num dx, num dy, num dz, num search)
    VAR robtarget pStart;
    VAR robtarget pEnd;
    VAR robtarget pFound;
    VAR jointtarget jFound;
    pStart := Shifted(p);
    MoveL pStart, vMove, fine, tProbe \WObj:=wobj0;
    pEnd := Offs(pStart, dx * search, dy * search, dz * search);
    SearchL \Stop, sdiProbe, pFound, pEnd, vSearch, tProbe \WObj:=wobj0;
    jFound := CalcJointT(pFound, tool0 \WObj:=wobj0);
    capt_p{seq} := pFound;
    capt_j{seq} := jFound;
    sent := seq;
    SendRow seq;
    MoveL Offs(pFound, -dx * RETRACT_MM, -dy * RETRACT_MM, -dz * RETRACT_MM), vMove, fine, tProbe \WObj:=wobj0;
  ERROR
    IF ERRNO = ERR_WHLSEARCH THEN
      ErrWrite "tcpcal", "nothing touched in the search move of touch " + NumToStr(seq, 0);
      Stop;
    ENDIF
    RAISE;
  ENDPROC

  PROC SendRow(num k)
    ! RAPID strings hold 80 characters: a row goes out in parts.
    SendPart NumToStr(k, 0) + "," + RowLabel(k) + ",";
    SendPart NumToStr(capt_p{k}.trans.x, 6) + "," + NumToStr(capt_p{k}.trans.y, 6) + "," + NumToStr(capt_p{k}.trans.z, 6) + ",";
    SendPart NumToStr(capt_p{k}.rot.q1, 9) + "," + NumToStr(capt_p{k}.rot.q2, 9) + ",";
    SendPart NumToStr(capt_p{k}.rot.q3, 9) + "," + NumToStr(capt_p{k}.rot.q4, 9) + ",";
    SendPart NumToStr(capt_j{k}.robax.rax_1, 6) + "," + NumToStr(capt_j{k}.robax.rax_2, 6) + "," + NumToStr(capt_j{k}.robax.rax_3, 6) + ",";
    SendLine NumToStr(capt_j{k}.robax.rax_4, 6) + "," + NumToStr(capt_j{k}.robax.rax_5, 6) + "," + NumToStr(capt_j{k}.robax.rax_6, 6);
  ENDPROC
"##;

/// `SendPreamble`: the protocol's comment lines and header.
fn preamble_proc(spec: &ProgramSpec, out: &mut String) {
    out.push_str("\n  PROC SendPreamble()\n");
    for line in spec.preamble() {
        send_text(&line, out);
    }
    send_text(spec.target.header(), out);
    out.push_str("  ENDPROC\n");
}

/// The statements that send the constant line `text`: RAPID strings hold 80 characters,
/// so a longer line goes out in parts (`SendPart`) and ends with `SendLine`.
fn send_text(text: &str, out: &mut String) {
    let chars: Vec<char> = text.chars().collect();
    let parts: Vec<String> = chars.chunks(70).map(|c| c.iter().collect()).collect();
    for (i, part) in parts.iter().enumerate() {
        let call = if i + 1 == parts.len() {
            "SendLine"
        } else {
            "SendPart"
        };
        let _ = writeln!(out, "    {call} \"{part}\";");
    }
}

/// `RowLabel(k)`: `stylus,group,kind` of row `k`.
fn row_label_func(spec: &ProgramSpec, out: &mut String) {
    out.push_str("\n  FUNC string RowLabel(num k)\n");
    let mut last = 0;
    for group in &spec.plan.groups {
        last += group.moves.len();
        let kind = if group.locate { "locate" } else { "sphere" };
        let _ = writeln!(
            out,
            "    IF k <= {last} RETURN \"{},{},{kind}\";",
            group.stylus, group.label
        );
    }
    out.push_str("    RETURN \"?,?,?\";\n  ENDFUNC\n");
}

/// Socket messaging: connect and resend everything, send a line, the locating exchange.
fn socket_procs(spec: &ProgramSpec, out: &mut String) {
    out.push_str(
        r##"
  PROC Connect()
    VAR num k;
    VAR num s;
    SocketClose sock;
    SocketCreate sock;
    SocketConnect sock, HOST, PORT \Time:=60;
    SendPreamble;
    FOR k FROM 1 TO sent DO
      SendRow k;
      s := LocateAfter(k);
      IF s > 0 THEN
        IF located_done{s} AskLocate s, FALSE;
      ENDIF
    ENDFOR
  ERROR
    IF ERRNO = ERR_SOCK_TIMEOUT OR ERRNO = ERR_SOCK_CLOSED THEN
      WaitTime 1;
      RETRY;
    ENDIF
    RAISE;
  ENDPROC

  PROC SendPart(string text)
    SocketSend sock \Str:=text;
  ERROR
    IF ERRNO = ERR_SOCK_CLOSED OR ERRNO = ERR_SOCK_TIMEOUT THEN
      Connect;
      TRYNEXT;
    ENDIF
    RAISE;
  ENDPROC

  PROC SendLine(string text)
    SocketSend sock \Str:=text + "\0A";
  ERROR
    IF ERRNO = ERR_SOCK_CLOSED OR ERRNO = ERR_SOCK_TIMEOUT THEN
      Connect;
      IF StrFind(text, 1, "#") = 1 RETRY;
      TRYNEXT;
    ENDIF
    RAISE;
  ENDPROC

  PROC AskLocate(num k, bool first)
    VAR string reply;
    VAR pos c;
    VAR bool ok;
    SendLocateLine k;
    SocketReceive sock \Str:=reply \Time:=60;
    ! The answer is one line `(X,Y,Z)` (mm) or `(0)`: without its line end, as a RAPID pos.
    reply := StrPart(reply, 1, StrFind(reply, 1, "\0A\0D") - 1);
    ok := StrToVal(StrMap(reply, "()", "[]"), c);
    IF NOT ok THEN
      ErrWrite "tcpcal", "the recorder refused the located centre: " + reply;
      Stop;
    ENDIF
    IF NOT first THEN
      IF Distance(c, located{k}) > 0.001 THEN
        ErrWrite "tcpcal", "after a reconnect the recorder answered another located centre";
        Stop;
      ENDIF
      RETURN;
    ENDIF
    IF Distance(c, PLANNED_CENTER) > MAX_SHIFT THEN
      ErrWrite "tcpcal", "the located centre is more than MAX_SHIFT from the planned one";
      Stop;
    ENDIF
    located{k} := c;
    located_done{k} := TRUE;
    shift := c - PLANNED_CENTER;
  ENDPROC
"##,
    );
    out.push_str("\n  FUNC num LocateAfter(num k)\n");
    let mut last = 0;
    for group in &spec.plan.groups {
        last += group.moves.len();
        if group.locate {
            let slot = spec
                .styli
                .iter()
                .position(|s| s.name == group.stylus)
                .unwrap_or(0)
                + 1;
            let _ = writeln!(out, "    IF k = {last} RETURN {slot};");
        }
    }
    out.push_str("    RETURN 0;\n  ENDFUNC\n\n  PROC SendLocateLine(num k)\n");
    for (i, s) in spec.styli.iter().enumerate() {
        let _ = writeln!(out, "    IF k = {} THEN", i + 1);
        send_text(&spec.locate_line(&s.name), out);
        out.push_str("    ENDIF\n");
    }
    out.push_str("  ENDPROC\n");
}
