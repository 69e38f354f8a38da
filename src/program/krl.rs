//! The KRL generator (KUKA): millimetres, `A, B, C` in degrees, `Status`/`Turn` on every
//! Cartesian target and an `E6AXIS` joint target at every group start. The trigger is
//! caught by a fast measurement input (`$MEAS_PULSE`), whose interrupt handler reads the
//! Cartesian and axis positions latched at the input's edge, `$POS_INT` and `$AXIS_INT`
//! (an ordinary `$IN` interrupt is only evaluated once per interpolation cycle).
//! Transport: EthernetKRL (a raw stream, end of line = byte 10, so the recorder gets
//! the same lines; its XML configuration is written beside the program) or the data
//! list: the captured poses stay in `CAPT_POS[]`/`CAPT_AXIS[]` of the `.dat`, read back
//! by `tcpcal import-krl-dat`.

use super::units::{join, kuka_status_turn, num};
use super::{ProgramSpec, Transport};
use crate::math::to_mm;
use crate::robot::{ArmConfiguration, Joints, Pose};
use std::fmt::Write as _;

/// The files of a KRL program: `.src`, `.dat` and, with EthernetKRL, the XML
/// configuration.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct KrlFiles {
    /// The program (`NAME.src`).
    pub src: String,
    /// Its data list (`NAME.dat`).
    pub dat: String,
    /// The EthernetKRL configuration (`NAME.xml`, for
    /// `C:\KRC\ROBOTER\Config\User\Common\EthernetKRL\`), with the socket transport.
    pub eki_xml: Option<String>,
}

/// The operator's checklist of a KUKA program.
const CHECKLIST: &[&str] = &[
    "$LOAD (tool load data) for the probe: set LOAD_DATA in the .dat (the program runs with $TOOL = $NULLFRAME: every pose is a flange pose).",
    "$BASE = $NULLFRAME and $ROBROOT: the positions are the robot base's (regenerate if the robot is not at $WORLD's origin).",
    "Program override: first run in T1 at a low override with a hand on the enabling switch; the calibration run at 100 % (the approach speed is the scenario's only at 100 %).",
    "SPHERE_X/Y/Z in the .dat: the sphere's position (moving it more than MAX_SHIFT needs a new program).",
    "PROBE_INPUT in the .dat: the fast measurement input ($MEAS_PULSE[n]) the probe is wired to.",
];

/// `{X …,Y …,Z …,A …,B …,C …,S …,T …,E1 0.0,…}` of a flange pose.
pub fn e6pos(pose: &Pose, configuration: &ArmConfiguration, joints: &Joints) -> String {
    let target = super::units::Target::Krl;
    let p = target.position(&pose.translation);
    let o = target.orientation(&pose.rotation);
    let (s, t) = kuka_status_turn(configuration, joints);
    format!(
        "{{X {},Y {},Z {},A {},B {},C {},S {s},T {t},E1 0.0,E2 0.0,E3 0.0,E4 0.0,E5 0.0,E6 0.0}}",
        num(p[0]),
        num(p[1]),
        num(p[2]),
        num(o[0]),
        num(o[1]),
        num(o[2])
    )
}

/// `{A1 …,…,A6 …,E1 0.0,…}` of joints (radians).
pub fn e6axis(joints: &Joints) -> String {
    let q = super::units::Target::Krl.joints(joints);
    format!(
        "{{A1 {},A2 {},A3 {},A4 {},A5 {},A6 {},E1 0.0,E2 0.0,E3 0.0,E4 0.0,E5 0.0,E6 0.0}}",
        num(q[0]),
        num(q[1]),
        num(q[2]),
        num(q[3]),
        num(q[4]),
        num(q[5])
    )
}

/// The program called `name` (a KRL name: letters, digits, `_`).
pub fn generate(spec: &ProgramSpec, name: &str) -> KrlFiles {
    let eki = spec.transport == Transport::Socket;
    KrlFiles {
        src: src(spec, name, eki),
        dat: dat(spec, name),
        eki_xml: eki.then(|| eki_xml(spec)),
    }
}

/// The `.dat`: parameters, every target, the capture arrays.
fn dat(spec: &ProgramSpec, name: &str) -> String {
    let plan = &spec.plan;
    let n = plan.touch_count();
    let c = spec.target.position(&plan.sphere_center);
    let mut out = String::new();
    let _ = writeln!(out, "DEFDAT {name} PUBLIC");
    let _ = writeln!(
        out,
        ";tcpcal: run={} touches={n} locate={} scenario={}",
        spec.run_id,
        u8::from(spec.locates()),
        spec.scenario_name
    );
    out.push_str(";===== Parameters: check every one before running =====\n");
    out.push_str("DECL INT PROBE_INPUT=1\n");
    out.push_str("DECL LOAD LOAD_DATA={M 0.5,CM {X 0.0,Y 0.0,Z 50.0,A 0.0,B 0.0,C 0.0},J {X 0.0,Y 0.0,Z 0.0}}\n");
    let _ = writeln!(out, "DECL REAL SPHERE_X={}", num(c[0]));
    let _ = writeln!(out, "DECL REAL SPHERE_Y={}", num(c[1]));
    let _ = writeln!(out, "DECL REAL SPHERE_Z={}", num(c[2]));
    let _ = writeln!(out, "DECL REAL APPROACH_SPEED={}", num(plan.approach_speed));
    let _ = writeln!(out, "DECL REAL RETRACT_MM={}", num(to_mm(plan.retract)));
    let _ = writeln!(out, "DECL REAL MAX_SHIFT={}", num(to_mm(spec.max_shift)));
    out.push_str(";===== End of parameters =====\n");
    let _ = writeln!(out, "DECL REAL PLANNED_X={}", num(c[0]));
    let _ = writeln!(out, "DECL REAL PLANNED_Y={}", num(c[1]));
    let _ = writeln!(out, "DECL REAL PLANNED_Z={}", num(c[2]));
    out.push_str("DECL REAL SHIFT_X=0.0\nDECL REAL SHIFT_Y=0.0\nDECL REAL SHIFT_Z=0.0\n");
    out.push_str("DECL BOOL HIT=FALSE\nDECL E6POS HIT_POS\nDECL E6AXIS HIT_AXIS\n");
    let _ = writeln!(out, "DECL INT CAPT_COUNT=0");
    let _ = writeln!(out, "DECL E6POS CAPT_POS[{n}]");
    let _ = writeln!(out, "DECL E6AXIS CAPT_AXIS[{n}]");
    for (seq, g, m) in spec.touches() {
        let group = &plan.groups[g];
        let mv = &group.moves[m];
        let _ = writeln!(
            out,
            "DECL E6POS TS_{seq}={}",
            e6pos(&mv.start, &group.configuration, &mv.joints)
        );
        if m == 0 {
            let _ = writeln!(out, "DECL E6AXIS TJ_{seq}={}", e6axis(&mv.joints));
        }
    }
    out.push_str("ENDDAT\n");
    out
}

/// The `.src`.
fn src(spec: &ProgramSpec, name: &str, eki: bool) -> String {
    let plan = &spec.plan;
    let mut out = String::new();
    for line in spec.header_lines(CHECKLIST) {
        let _ = writeln!(out, "; {line}");
    }
    out.push_str("; Capture: fast measurement input $MEAS_PULSE[PROBE_INPUT]; $POS_INT / $AXIS_INT hold the\n");
    out.push_str(
        "; position latched at the input's edge (the fast measurement hardware's resolution, not\n",
    );
    out.push_str(
        "; the interpolation cycle: an ordinary $IN interrupt would only be seen once per\n",
    );
    out.push_str(
        "; interpolation cycle, 12 ms on a KR C4 by default, i.e. 0.06 mm at 5 mm/s; check your\n",
    );
    out.push_str(
        "; controller's documentation for the latch). KRL REALs are 32-bit: about 7 digits.\n",
    );
    let _ = writeln!(out, "DEF {name}()");
    out.push_str("  DECL INT K\n");
    out.push_str("  INI_TCPCAL()\n");
    out.push_str("  INTERRUPT DECL 10 WHEN $MEAS_PULSE[PROBE_INPUT]==TRUE DO PROBE_HIT()\n");
    if eki {
        out.push_str("  EKI_CONNECT()\n");
    }
    let mut seq = 0;
    for group in &plan.groups {
        let _ = writeln!(
            out,
            "  ; stylus `{}`, group {} ({}): configuration {}",
            group.stylus,
            group.label,
            if group.locate { "locate" } else { "sphere" },
            group.configuration.describe()
        );
        let _ = writeln!(out, "  GROUP_START(TJ_{}, TS_{})", seq + 1, seq + 1);
        for m in &group.moves {
            seq += 1;
            let d = [m.direction.x, m.direction.y, m.direction.z];
            let _ = writeln!(
                out,
                "  TOUCH({seq}, TS_{seq}, {}, {})",
                join(&d, ", "),
                num(to_mm(m.search))
            );
            if eki {
                let kind = if group.locate { "locate" } else { "sphere" };
                let _ = writeln!(
                    out,
                    "  SEND_ROW({seq}, \"{},{},{kind}\")",
                    group.stylus, group.label
                );
            }
        }
        if group.locate && eki {
            let _ = writeln!(out, "  ASK_LOCATE(\"{}\")", spec.locate_line(&group.stylus));
        }
    }
    if eki {
        out.push_str("  SEND_LINE(\"# end\")\n  EKI_Close(\"tcpcal\")\n");
    }
    out.push_str("END\n\n");
    out.push_str(KRL_FUNCTIONS);
    if eki {
        out.push_str(&krl_eki_functions(spec));
    }
    out
}

/// The subprograms every KRL program has.
const KRL_FUNCTIONS: &str = r##"DEF INI_TCPCAL()
  $TOOL = $NULLFRAME
  $BASE = $NULLFRAME
  $LOAD = LOAD_DATA
  SHIFT_X = SPHERE_X - PLANNED_X
  SHIFT_Y = SPHERE_Y - PLANNED_Y
  SHIFT_Z = SPHERE_Z - PLANNED_Z
  IF SQRT(SHIFT_X*SHIFT_X + SHIFT_Y*SHIFT_Y + SHIFT_Z*SHIFT_Z) > MAX_SHIFT THEN
    HALT ; SPHERE_X/Y/Z moved more than MAX_SHIFT from the planned centre: generate the program again
  ENDIF
  $VEL.CP = 0.1
  $ACC.CP = 1.0
END

DEF SHIFTED(P:OUT)
  DECL E6POS P
  P.X = P.X + SHIFT_X
  P.Y = P.Y + SHIFT_Y
  P.Z = P.Z + SHIFT_Z
END

DEF GROUP_START(J:IN, P:IN)
  DECL E6AXIS J
  DECL E6POS P, Q
  IF (SHIFT_X == 0.0) AND (SHIFT_Y == 0.0) AND (SHIFT_Z == 0.0) THEN
    PTP J
  ELSE
    Q = P
    SHIFTED(Q)
    PTP Q ; Status and Turn of the planned configuration
  ENDIF
END

DEF TOUCH(SEQ:IN, P:IN, DX:IN, DY:IN, DZ:IN, SEARCH:IN)
  DECL INT SEQ
  DECL E6POS P, START, FINISH, BACK
  DECL REAL DX, DY, DZ, SEARCH
  START = P
  SHIFTED(START)
  $VEL.CP = 0.1
  LIN START
  FINISH = START
  FINISH.X = START.X + DX*SEARCH
  FINISH.Y = START.Y + DY*SEARCH
  FINISH.Z = START.Z + DZ*SEARCH
  HIT = FALSE
  $MEAS_PULSE[PROBE_INPUT] = FALSE
  $VEL.CP = APPROACH_SPEED
  SEARCH_MOVE(FINISH)
  IF NOT HIT THEN
    HALT ; nothing touched in the search move
  ENDIF
  CAPT_POS[SEQ] = HIT_POS
  CAPT_AXIS[SEQ] = HIT_AXIS
  CAPT_COUNT = SEQ
  BACK = $POS_ACT
  BACK.X = BACK.X - DX*RETRACT_MM
  BACK.Y = BACK.Y - DY*RETRACT_MM
  BACK.Z = BACK.Z - DZ*RETRACT_MM
  $VEL.CP = 0.1
  LIN BACK
END

DEF SEARCH_MOVE(FINISH:IN)
  DECL E6POS FINISH
  INTERRUPT ON 10
  LIN FINISH
  INTERRUPT OFF 10
END

DEF PROBE_HIT()
  INTERRUPT OFF 10
  HIT_POS = $POS_INT
  HIT_AXIS = $AXIS_INT
  HIT = TRUE
  BRAKE F
  RESUME
END
"##;

/// Sending rows over EthernetKRL, resending all after a reconnect, the locating
/// exchange.
fn krl_eki_functions(spec: &ProgramSpec) -> String {
    let mut out = String::from("\nDEF EKI_CONNECT()\n  DECL EKI_STATUS RET\n  DECL INT K\n");
    out.push_str("  RET = EKI_Init(\"tcpcal\")\n  RET = EKI_Open(\"tcpcal\")\n");
    for line in spec.preamble() {
        let _ = writeln!(out, "  SEND_RAW(\"{line}\")");
    }
    let _ = writeln!(out, "  SEND_RAW(\"{}\")", spec.target.header());
    out.push_str(
        "  FOR K = 1 TO CAPT_COUNT\n    SEND_ROW_RAW(K)\n    RESEND_LOCATE(K)\n  ENDFOR\nEND\n",
    );
    out.push_str("\nDEF RESEND_LOCATE(K:IN)\n  DECL INT K\n");
    let mut last = 0;
    for group in &spec.plan.groups {
        last += group.moves.len();
        if group.locate {
            let _ = writeln!(
                out,
                "  IF K == {last} THEN\n    SEND_RAW(\"{}\")\n    READ_REPLY(FALSE)\n  ENDIF",
                spec.locate_line(&group.stylus)
            );
        }
    }
    out.push_str("END\n\nDEF ROW_LABEL(K:IN, LABEL[]:OUT)\n  DECL INT K\n  DECL CHAR LABEL[]\n");
    let mut last = 0;
    for group in &spec.plan.groups {
        let first = last + 1;
        last += group.moves.len();
        let kind = if group.locate { "locate" } else { "sphere" };
        let _ = writeln!(
            out,
            "  IF (K >= {first}) AND (K <= {last}) THEN\n    LABEL[] = \"{},{},{kind}\"\n  ENDIF",
            group.stylus, group.label
        );
    }
    out.push_str("END\n");
    out.push_str(KRL_EKI_COMMON);
    out
}

/// The EthernetKRL subprograms that do not depend on the plan.
const KRL_EKI_COMMON: &str = r##"
DEF SEND_ROW(K:IN, LABEL[]:IN)
  DECL INT K
  DECL CHAR LABEL[]
  SEND_ROW_RAW(K)
END

DEF SEND_ROW_RAW(K:IN)
  DECL INT K, OFFSET
  DECL STATE_T STATE
  DECL CHAR LINE[256], LABEL[64]
  DECL E6POS P
  DECL E6AXIS J
  P = CAPT_POS[K]
  J = CAPT_AXIS[K]
  ROW_LABEL(K, LABEL[])
  OFFSET = 0
  SWRITE(LINE[], STATE, OFFSET, "%d,%s,%.6f,%.6f,%.6f,%.7f,%.7f,%.7f,%.7f,%.7f,%.7f,%.7f,%.7f,%.7f", K, LABEL[], P.X, P.Y, P.Z, P.A, P.B, P.C, J.A1, J.A2, J.A3, J.A4, J.A5, J.A6)
  SEND_RAW(LINE[])
END

DEF SEND_LINE(TEXT[]:IN)
  DECL CHAR TEXT[]
  SEND_RAW(TEXT[])
END

DEF SEND_RAW(TEXT[]:IN)
  DECL CHAR TEXT[], LINE[257]
  DECL EKI_STATUS RET
  DECL INT OFFSET
  DECL STATE_T STATE
  OFFSET = 0
  SWRITE(LINE[], STATE, OFFSET, "%s%c", TEXT[], 10)
  RET = EKI_Send("tcpcal", LINE[])
  IF RET.Msg_No <> 0 THEN
    EKI_Close("tcpcal")
    WAIT SEC 1.0
    EKI_CONNECT() ; sends the preamble and every captured row again
  ENDIF
END

DEF ASK_LOCATE(TEXT[]:IN)
  DECL CHAR TEXT[]
  SEND_RAW(TEXT[])
  READ_REPLY(TRUE)
END

DEF READ_REPLY(APPLY:IN)
  DECL BOOL APPLY
  DECL EKI_STATUS RET
  DECL CHAR REPLY[256]
  DECL INT OFFSET
  DECL STATE_T STATE
  DECL REAL X, Y, Z
  WAIT FOR $FLAG[1] ; EthernetKRL sets it when a line arrived (Set_Flag in the XML)
  RET = EKI_GetString("tcpcal", "Reply", REPLY[])
  $FLAG[1] = FALSE
  OFFSET = 0
  SREAD(REPLY[], STATE, OFFSET, "(%r,%r,%r)", X, Y, Z)
  IF STATE.RET1 <> #CMD_OK THEN
    HALT ; the recorder refused the located centre (answer (0)): see its output
  ENDIF
  IF APPLY THEN
    IF SQRT((X-PLANNED_X)*(X-PLANNED_X) + (Y-PLANNED_Y)*(Y-PLANNED_Y) + (Z-PLANNED_Z)*(Z-PLANNED_Z)) > MAX_SHIFT THEN
      HALT ; the located centre is more than MAX_SHIFT from the planned one
    ENDIF
    SHIFT_X = X - PLANNED_X
    SHIFT_Y = Y - PLANNED_Y
    SHIFT_Z = Z - PLANNED_Z
  ENDIF
END
"##;

/// The EthernetKRL configuration: the robot is the client of the recorder; raw
/// streams end at byte 10, both ways.
fn eki_xml(spec: &ProgramSpec) -> String {
    format!(
        r##"<!-- tcpcal {version}: EthernetKRL configuration of the program for scenario `{name}` (run {run}).
     Copy to C:\KRC\ROBOTER\Config\User\Common\EthernetKRL\tcpcal.xml. The robot connects to
     `tcpcal record` at {host}:{port}; lines go out as a raw stream ending at byte 10 (the
     recorder protocol v1), the locate answer comes back the same way and sets $FLAG[1]. -->
<ETHERNETKRL>
  <CONFIGURATION>
    <EXTERNAL>
      <IP>{host}</IP>
      <PORT>{port}</PORT>
      <TYPE>Server</TYPE>
    </EXTERNAL>
    <INTERNAL>
      <ENVIRONMENT>Program</ENVIRONMENT>
      <BUFFERING Limit="512"/>
      <BUFFSIZE Limit="16384"/>
      <TIMEOUT Connect="60000"/>
      <ALIVE Set_Flag="2"/>
      <PROTOCOL>TCP</PROTOCOL>
      <MESSAGES Display="error" Logging="error"/>
    </INTERNAL>
  </CONFIGURATION>
  <RECEIVE>
    <RAW>
      <ELEMENT Tag="Reply" Type="STREAM" EOS="10" Size="256" Set_Flag="1"/>
    </RAW>
  </RECEIVE>
  <SEND>
    <RAW>
      <ELEMENT Tag="Line" Type="STREAM" EOS="10"/>
    </RAW>
  </SEND>
</ETHERNETKRL>
"##,
        version = ProgramSpec::version(),
        name = spec.scenario_name,
        run = spec.run_id,
        host = spec.host,
        port = spec.port
    )
}
