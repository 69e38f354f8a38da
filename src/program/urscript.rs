//! The URScript generator (Universal Robots): metres, rotation vectors, joints in
//! radians; a thread watches the probe's digital input every control cycle, the search
//! move is stopped with `stopl`, the joints of the trigger cycle come from
//! `get_actual_joint_positions_history()` and the flange pose from `get_forward_kin`
//! (not `tool_contact()`, which is force-based). Touches go to the recorder over a
//! socket; every captured row is kept and all are sent again after a reconnect.

use super::units::{join, num};
use super::{ProgramSpec, urscript_plan};
use std::fmt::Write as _;

/// The operator's checklist of a UR program.
const CHECKLIST: &[&str] = &[
    "PAYLOAD_KG and PAYLOAD_COG below: the probe's mass and centre of gravity (the program sets them).",
    "The program sets the TCP to the flange (set_tcp(p[0,0,0,0,0,0])): every pose is a flange pose.",
    "Speed slider: first run in a reduced speed with a hand on the stop; the calibration run at 100 % (the approach speed is the scenario's only at 100 %).",
    "SPHERE_CENTER below: the sphere's position in the base frame (moving it more than MAX_SHIFT needs a new program).",
    "PROBE_INPUT and PROBE_TRIGGERED below: the probe's standard digital input and its level when triggered.",
    "HOST and PORT below: where `tcpcal record` listens; start the recorder first.",
];

/// A URScript pose literal of `p` (metres) and rotation vector `r` (radians).
fn pose(p: &[f64; 3], r: &[f64]) -> String {
    format!("p[{},{}]", join(p, ","), join(r, ","))
}

/// The program text.
pub fn generate(spec: &ProgramSpec) -> String {
    let target = spec.target;
    let plan = &spec.plan;
    let n = spec.touch_capacity();
    let mut out = String::new();
    for line in spec.header_lines(CHECKLIST) {
        let _ = writeln!(out, "# {line}");
    }
    let _ = writeln!(
        out,
        "# Capture: a thread reads the probe input every control cycle (2 ms on e-Series, 8 ms on CB3); the joints of the cycle it changed in come from the controller's joint history (TRIGGER_HISTORY_STEPS cycles back, 0: that cycle)."
    );
    let _ = writeln!(
        out,
        "# Numbers: URScript floats are 32-bit (about 7 significant digits); they are written and sent with 9 decimals."
    );
    out.push_str("def tcpcal_probe():\n");
    out.push_str("  # ===== Parameters: check every one before running =====\n");
    let c = plan.sphere_center;
    let _ = writeln!(out, "  PROBE_INPUT = 0");
    let _ = writeln!(out, "  PROBE_TRIGGERED = True");
    let _ = writeln!(out, "  TRIGGER_HISTORY_STEPS = 0");
    let _ = writeln!(out, "  PAYLOAD_KG = 0.5");
    let _ = writeln!(out, "  PAYLOAD_COG = [0.0, 0.0, 0.05]");
    let _ = writeln!(
        out,
        "  SPHERE_CENTER = [{}]",
        join(&target.position(&c), ", ")
    );
    let _ = writeln!(out, "  HOST = \"{}\"", spec.host);
    let _ = writeln!(out, "  PORT = {}", spec.port);
    let _ = writeln!(out, "  APPROACH_SPEED = {}", num(plan.approach_speed));
    let _ = writeln!(out, "  MOVE_SPEED = 0.05");
    let _ = writeln!(out, "  MOVE_ACCEL = 0.5");
    let _ = writeln!(out, "  STOP_DECEL = 2.0");
    let _ = writeln!(out, "  RETRACT = {}", num(plan.retract));
    let _ = writeln!(out, "  MAX_SHIFT = {}", num(spec.max_shift));
    let _ = writeln!(out, "  LOCATE_TIMEOUT = 60.0");
    out.push_str("  # ===== End of parameters =====\n");
    let _ = writeln!(
        out,
        "  PLANNED_CENTER = [{}]",
        join(&target.position(&c), ", ")
    );
    let _ = writeln!(out, "  EXPECTED_TOUCHES = {n}");
    out.push_str("  set_tcp(p[0,0,0,0,0,0])\n  set_payload(PAYLOAD_KG, PAYLOAD_COG)\n");
    let zeros = vec!["0.0"; 6 * n].join(",");
    let _ = writeln!(out, "  global captured = [{zeros}]");
    let located_zeros = vec!["0.0"; 3 * spec.styli.len().max(1)].join(",");
    let _ = writeln!(out, "  global located = [{located_zeros}]");
    let located_flags = vec!["False"; spec.styli.len().max(1)].join(",");
    let _ = writeln!(out, "  global located_done = [{located_flags}]");
    out.push_str(concat!(
        "  global sent = 0\n",
        "  global shift = [SPHERE_CENTER[0] - PLANNED_CENTER[0], SPHERE_CENTER[1] - PLANNED_CENTER[1], SPHERE_CENTER[2] - PLANNED_CENTER[2]]\n",
        "  global watching = False\n",
        "  global triggered = False\n",
        "  global trigger_q = [0.0, 0.0, 0.0, 0.0, 0.0, 0.0]\n",
        "  global search_done = False\n",
        "  global search_end = p[0, 0, 0, 0, 0, 0]\n",
        "  if norm(shift) > MAX_SHIFT:\n",
        "    popup(\"SPHERE_CENTER is more than MAX_SHIFT from the centre this program was generated for: generate it again\", error=True, blocking=True)\n",
        "    halt\n",
        "  end\n",
    ));
    if spec.planned_max.is_some() {
        urscript_plan::globals(n, &mut out);
    }
    out.push_str(FUNCTIONS);
    if spec.planned_max.is_some() {
        out.push_str(urscript_plan::FUNCTIONS);
    }
    // The fixed lines of the protocol and the label of every row.
    out.push_str("  def send_preamble():\n");
    for line in spec.preamble() {
        let _ = writeln!(
            out,
            "    if not socket_send_line(\"{line}\", \"rec\"):\n      return False\n    end"
        );
    }
    let _ = writeln!(
        out,
        "    if not socket_send_line(\"{}\", \"rec\"):\n      return False\n    end",
        target.header()
    );
    out.push_str("    return True\n  end\n");
    if spec.planned_max.is_some() {
        urscript_plan::labels(spec, |s| stylus_slot(spec, s), &mut out);
    } else {
        row_labels(spec, &mut out);
    }
    locate_functions(spec, &mut out);
    out.push_str(CONNECT);
    out.push_str("  watcher = run probe_watch()\n  connect()\n");
    if spec.planned_max.is_some() {
        let ur_pose = |p: &crate::robot::Pose| {
            pose(
                &target.position(&p.translation),
                &target.orientation(&p.rotation),
            )
        };
        urscript_plan::body(spec, |s| stylus_slot(spec, s), ur_pose, &mut out);
    }
    let fixed = if spec.planned_max.is_some() {
        &[][..]
    } else {
        &plan.groups[..]
    };
    let mut seq = 0;
    for group in fixed {
        let _ = writeln!(
            out,
            "  # stylus `{}`, group {} ({}): configuration {}",
            group.stylus,
            group.label,
            if group.locate { "locate" } else { "sphere" },
            group.configuration.describe()
        );
        let first = &group.moves[0];
        let _ = writeln!(
            out,
            "  tcpcal_group({}, [{}])",
            pose(
                &target.position(&first.start.translation),
                &target.orientation(&first.start.rotation)
            ),
            join(&target.joints(&first.joints), ",")
        );
        for m in &group.moves {
            seq += 1;
            let _ = writeln!(
                out,
                "  tcpcal_touch({seq}, {}, [{}], {})",
                pose(
                    &target.position(&m.start.translation),
                    &target.orientation(&m.start.rotation)
                ),
                join(&[m.direction.x, m.direction.y, m.direction.z], ","),
                num(target.length(m.search))
            );
        }
        if group.locate {
            let k = stylus_slot(spec, &group.stylus);
            let _ = writeln!(out, "  ask_locate({k}, True)");
        }
    }
    out.push_str("  send(\"# end\")\n  kill watcher\n  socket_close(\"rec\")\n");
    out.push_str("  popup(\"tcpcal: all touches sent\", blocking=False)\nend\n");
    out
}

/// Index of stylus `name` in the spec's styli.
fn stylus_slot(spec: &ProgramSpec, name: &str) -> usize {
    spec.styli.iter().position(|s| s.name == name).unwrap_or(0)
}

/// `row_label(seq)`: `stylus,group,kind` of row `seq`, and `locate_after(seq)`: the
/// stylus slot whose locating group row `seq` ends (−1 for none).
fn row_labels(spec: &ProgramSpec, out: &mut String) {
    out.push_str("  def row_label(k):\n");
    let mut last = 0;
    let mut ends = Vec::new();
    for (i, group) in spec.plan.groups.iter().enumerate() {
        last += group.moves.len();
        let kind = if group.locate { "locate" } else { "sphere" };
        let keyword = if i == 0 { "if" } else { "elif" };
        let _ = writeln!(
            out,
            "    {keyword} k <= {last}:\n      return \"{},{},{kind}\"",
            group.stylus, group.label
        );
        if group.locate {
            ends.push((last, stylus_slot(spec, &group.stylus)));
        }
    }
    out.push_str("    end\n    return \"?,?,?\"\n  end\n");
    out.push_str("  def locate_after(k):\n");
    for (last, slot) in ends {
        let _ = writeln!(out, "    if k == {last}:\n      return {slot}\n    end");
    }
    out.push_str("    return -1\n  end\n");
}

/// `locate_line(k)`: the `# locate:` line of stylus slot `k`.
fn locate_functions(spec: &ProgramSpec, out: &mut String) {
    out.push_str("  def locate_line(k):\n");
    for (i, s) in spec.styli.iter().enumerate() {
        let _ = writeln!(
            out,
            "    if k == {i}:\n      return \"{}\"\n    end",
            spec.locate_line(&s.name)
        );
    }
    out.push_str("    return \"# locate: ?\"\n  end\n");
}

/// Number formatting, shifted targets, the capture thread and one touch.
const FUNCTIONS: &str = r##"  def fmt(x):
    s = ""
    if x < 0:
      s = "-"
      x = -x
    end
    ip = floor(x)
    f = floor((x - ip) * 1000000000.0 + 0.5)
    if f >= 1000000000:
      ip = ip + 1
      f = f - 1000000000
    end
    fs = to_str(f)
    while str_len(fs) < 9:
      fs = str_cat("0", fs)
    end
    return str_cat(str_cat(s, str_cat(to_str(ip), ".")), fs)
  end
  def shifted(pose):
    return p[pose[0] + shift[0], pose[1] + shift[1], pose[2] + shift[2], pose[3], pose[4], pose[5]]
  end
  def row_text(k):
    i = (k - 1) * 6
    q = [captured[i], captured[i + 1], captured[i + 2], captured[i + 3], captured[i + 4], captured[i + 5]]
    f = get_forward_kin(q, tcp=p[0, 0, 0, 0, 0, 0])
    s = str_cat(str_cat(to_str(k), ","), row_label(k))
    j = 0
    while j < 6:
      s = str_cat(str_cat(s, ","), fmt(f[j]))
      j = j + 1
    end
    j = 0
    while j < 6:
      s = str_cat(str_cat(s, ","), fmt(q[j]))
      j = j + 1
    end
    return s
  end
  thread probe_watch():
    while True:
      if watching and not triggered:
        if get_standard_digital_in(PROBE_INPUT) == PROBE_TRIGGERED:
          trigger_q = get_actual_joint_positions_history(TRIGGER_HISTORY_STEPS)
          triggered = True
        end
      end
      sync()
    end
  end
  thread search_move():
    movel(search_end, a=MOVE_ACCEL, v=APPROACH_SPEED)
    search_done = True
  end
  def tcpcal_group(pose, q):
    if norm(shift) > 0:
      q = get_inverse_kin(shifted(pose), qnear=q)
    end
    movej(q, a=1.0, v=0.5)
  end
  def tcpcal_touch(k, pose, dir, search):
    start = shifted(pose)
    movel(start, a=MOVE_ACCEL, v=MOVE_SPEED)
    if get_standard_digital_in(PROBE_INPUT) == PROBE_TRIGGERED:
      popup(str_cat("tcpcal: the probe is triggered at the start of touch ", to_str(k)), error=True, blocking=True)
      halt
    end
    search_end = p[start[0] + dir[0] * search, start[1] + dir[1] * search, start[2] + dir[2] * search, start[3], start[4], start[5]]
    triggered = False
    search_done = False
    watching = True
    mover = run search_move()
    while not triggered and not search_done:
      sync()
    end
    kill mover
    stopl(STOP_DECEL)
    watching = False
    if not triggered:
      popup(str_cat("tcpcal: nothing touched in the search of touch ", to_str(k)), error=True, blocking=True)
      halt
    end
    i = (k - 1) * 6
    j = 0
    while j < 6:
      captured[i + j] = trigger_q[j]
      j = j + 1
    end
    sent = k
    send(row_text(k))
    now = get_actual_tcp_pose()
    movel(p[now[0] - dir[0] * RETRACT, now[1] - dir[1] * RETRACT, now[2] - dir[2] * RETRACT, now[3], now[4], now[5]], a=MOVE_ACCEL, v=MOVE_SPEED)
  end
"##;

/// Connecting, resending everything, the locating exchange.
const CONNECT: &str = r##"  def ask_locate(k, first):
    if first:
      send(locate_line(k))
    elif not socket_send_line(locate_line(k), "rec"):
      return False
    end
    reply = socket_read_ascii_float(3, "rec", LOCATE_TIMEOUT)
    if reply[0] != 3:
      if first:
        popup("tcpcal: the recorder refused the located centre (or did not answer): see its output", error=True, blocking=True)
        halt
      end
      return False
    end
    c = [reply[1], reply[2], reply[3]]
    if not first:
      d = [c[0] - located[3 * k], c[1] - located[3 * k + 1], c[2] - located[3 * k + 2]]
      if norm(d) > 0.000001:
        popup("tcpcal: after a reconnect the recorder answered another located centre", error=True, blocking=True)
        halt
      end
      return True
    end
    new_shift = [c[0] - PLANNED_CENTER[0], c[1] - PLANNED_CENTER[1], c[2] - PLANNED_CENTER[2]]
    if norm(new_shift) > MAX_SHIFT:
      popup("tcpcal: the located centre is more than MAX_SHIFT from the planned one", error=True, blocking=True)
      halt
    end
    located[3 * k] = c[0]
    located[3 * k + 1] = c[1]
    located[3 * k + 2] = c[2]
    located_done[k] = True
    shift = new_shift
    return True
  end
  def resend_all():
    if not send_preamble():
      return False
    end
    k = 1
    while k <= sent:
      if not socket_send_line(row_text(k), "rec"):
        return False
      end
      s = locate_after(k)
      if s >= 0:
        if located_done[s]:
          if not ask_locate(s, False):
            return False
          end
        end
      end
      k = k + 1
    end
    return True
  end
  def connect():
    while True:
      socket_close("rec")
      if socket_open(HOST, PORT, "rec"):
        if resend_all():
          return True
        end
      end
      sleep(1.0)
    end
  end
  def send(text):
    if not socket_send_line(text, "rec"):
      connect()
      if text == "# end" or str_find(text, "# locate:") == 0:
        send(text)
      end
    end
  end
"##;
