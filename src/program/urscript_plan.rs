//! The planned mode of the URScript generator (`program --plan`): the pattern's groups
//! ask `tcpcal record --plan` for each next move (`# next: stylus=S group=G`, answered
//! `(X,Y,Z,RX,RY,RZ,DX,DY,DZ,S)` in metres and radians, `(0)` when the group is done,
//! `(-1)` when the recorder refuses the planner's target: the program halts). Rows are
//! numbered as they are made; each row's group is kept so a reconnect resends the same
//! rows, and a request whose answer did not arrive is sent again after the reconnect.

use super::ProgramSpec;
use super::units::{join, num};
use std::fmt::Write as _;

/// The globals of planned mode (`n`: the announced touch capacity).
pub(super) fn globals(n: usize, out: &mut String) {
    let zeros = vec!["0"; n.max(1)].join(",");
    let _ = writeln!(out, "  global row_group = [{zeros}]");
    out.push_str("  global next_seq = 0\n");
}

/// `row_label(k)` from the group of row `k`, `group_label(g)`, `next_line(g)`,
/// `locate_slot(g)` and `locate_after(k)` (the stylus slot whose locating group row `k`
/// ends, −1 for none).
pub(super) fn labels(spec: &ProgramSpec, slot: impl Fn(&str) -> usize, out: &mut String) {
    out.push_str("  def group_label(g):\n");
    for (i, group) in spec.plan.groups.iter().enumerate() {
        let kind = if group.locate { "locate" } else { "sphere" };
        let _ = writeln!(
            out,
            "    if g == {i}:\n      return \"{},{},{kind}\"\n    end",
            group.stylus, group.label
        );
    }
    out.push_str("    return \"?,?,?\"\n  end\n");
    out.push_str("  def row_label(k):\n    return group_label(row_group[k - 1])\n  end\n");
    out.push_str("  def next_line(g):\n");
    for (i, group) in spec.plan.groups.iter().enumerate() {
        if !group.locate {
            let _ = writeln!(
                out,
                "    if g == {i}:\n      return \"{}\"\n    end",
                spec.next_line(&group.stylus, &group.label)
            );
        }
    }
    out.push_str("    return \"# next: ?\"\n  end\n");
    out.push_str("  def locate_slot(g):\n");
    for (i, group) in spec.plan.groups.iter().enumerate() {
        if group.locate {
            let _ = writeln!(
                out,
                "    if g == {i}:\n      return {}\n    end",
                slot(&group.stylus)
            );
        }
    }
    out.push_str("    return -1\n  end\n");
    out.push_str(concat!(
        "  def locate_after(k):\n",
        "    if k < sent:\n",
        "      if row_group[k] == row_group[k - 1]:\n",
        "        return -1\n",
        "      end\n",
        "    end\n",
        "    return locate_slot(row_group[k - 1])\n",
        "  end\n",
    ));
}

/// Making a numbered touch, asking for the next one, running a planned group.
pub(super) const FUNCTIONS: &str = r##"  def unshifted(pose):
    return p[pose[0] - shift[0], pose[1] - shift[1], pose[2] - shift[2], pose[3], pose[4], pose[5]]
  end
  def tcpcal_next_touch(g, pose, dir, search):
    if next_seq >= EXPECTED_TOUCHES:
      popup("tcpcal: more touches than the program announced", error=True, blocking=True)
      halt
    end
    next_seq = next_seq + 1
    row_group[next_seq - 1] = g
    tcpcal_touch(next_seq, pose, dir, search)
  end
  def ask_next(g):
    tries = 0
    while True:
      if socket_send_line(next_line(g), "rec"):
        reply = socket_read_ascii_float(10, "rec", LOCATE_TIMEOUT)
        if reply[0] == 10:
          return reply
        end
        if reply[0] == 1:
          if reply[1] == 0:
            return reply
          end
          popup("tcpcal: the recorder refused the next target of the group (outside its bounds): see its output", error=True, blocking=True)
          halt
        end
      end
      tries = tries + 1
      if tries > 3:
        popup("tcpcal: the recorder did not answer the next target of the group", error=True, blocking=True)
        halt
      end
      connect()
    end
  end
  def tcpcal_planned_group(g, pose, dir, search):
    tcpcal_next_touch(g, pose, dir, search)
    while True:
      reply = ask_next(g)
      if reply[0] != 10:
        return True
      end
      start = p[reply[1], reply[2], reply[3], reply[4], reply[5], reply[6]]
      tcpcal_next_touch(g, unshifted(start), [reply[7], reply[8], reply[9]], reply[10])
    end
  end
"##;

/// The program's body in planned mode: each group's configuration as in the fixed
/// mode, the locating groups' touches as planned, each planned group's first touch as
/// planned and the rest asked for.
pub(super) fn body(
    spec: &ProgramSpec,
    slot: impl Fn(&str) -> usize,
    pose: impl Fn(&crate::robot::Pose) -> String,
    out: &mut String,
) {
    let target = spec.target;
    for (i, group) in spec.plan.groups.iter().enumerate() {
        let _ = writeln!(
            out,
            "  # stylus `{}`, group {} ({}): configuration {}",
            group.stylus,
            group.label,
            if group.locate {
                "locate"
            } else {
                "sphere, planned by the recorder"
            },
            group.configuration.describe()
        );
        let first = &group.moves[0];
        let _ = writeln!(
            out,
            "  tcpcal_group({}, [{}])",
            pose(&first.start),
            join(&target.joints(&first.joints), ",")
        );
        let call = |m: &super::targets::PlannedMove, f: &str| {
            format!(
                "  {f}({i}, {}, [{}], {})\n",
                pose(&m.start),
                join(&[m.direction.x, m.direction.y, m.direction.z], ","),
                num(target.length(m.search))
            )
        };
        if group.locate {
            for m in &group.moves {
                out.push_str(&call(m, "tcpcal_next_touch"));
            }
            let _ = writeln!(out, "  ask_locate({}, True)", slot(&group.stylus));
        } else {
            let _ = writeln!(
                out,
                "  # the pole touch, then after each touch the recorder is asked `{}`",
                spec.next_line(&group.stylus, &group.label)
            );
            out.push_str(&call(first, "tcpcal_planned_group"));
        }
    }
}
