//! The answer to a `# next: stylus=S group=G` request of the run being recorded
//! (`tcpcal record --plan`): the group's rows received so far, planned by
//! [`super::next_answer`]. Deterministic from the recorded rows, so a reconnect that
//! resends them gets the same answers.

use super::header::Header;
use super::next_answer::{NextAnswer, PlanContext};
use super::progress::Output;
use super::recording::{Action, Recording, item, three};
use super::row_check::check_row;
use crate::math::{Mat3, Vec3};
use crate::program::units::Target;

impl Recording {
    /// Answers `# next:{request}` with `plan` (`None`: not recording with `--plan`,
    /// refused) from the group's recorded rows with `seq` up to `upto` (the last row the
    /// connection sent).
    pub(super) fn next(
        &self,
        request: &str,
        plan: Option<&PlanContext>,
        upto: u64,
        out: &Output,
    ) -> Action {
        let answer = self.next_answer(request, plan, upto);
        let target = self.target();
        let reply = answer.reply(target);
        match &answer {
            NextAnswer::Refused(why) => {
                out.warn(&format!("next target refused, answered {reply}: {why}"));
            }
            NextAnswer::Done => out.event(&format!("`# next:{request}`: group done, answered (0)")),
            NextAnswer::Move { .. } => {}
        }
        Action::Reply(reply)
    }

    /// Answers `# next:{request}` sent before the connection's header: its rows are not
    /// known yet, so it is refused (the program stops rather than waits for an answer)
    /// and not written to the log.
    pub(super) fn next_before_header(&mut self, request: &str, out: &Output) -> Action {
        self.rejected += 1;
        let reply = NextAnswer::Refused(String::new()).reply(self.target());
        out.warn(&format!(
            "received line {}: `# next:{request}` before the header: not written, answered {reply}; a program sends its header first",
            self.line
        ));
        Action::Reply(reply)
    }

    fn next_answer(&self, request: &str, plan: Option<&PlanContext>, upto: u64) -> NextAnswer {
        let Some(plan) = plan else {
            return NextAnswer::Refused(
                "a `# next:` request, but the recorder was not started with --plan SCENARIO".into(),
            );
        };
        let (Some(stylus), Some(group)) = (item(request, "stylus"), item(request, "group")) else {
            return NextAnswer::Refused(format!(
                "`# next:{request}`: expected stylus=NAME group=LABEL"
            ));
        };
        if let Some(named) = self.program_item("scenario") {
            if named != plan.scenario_name {
                return NextAnswer::Refused(format!(
                    "the program was generated for scenario `{named}`, the recorder plans with `{}` (--plan)",
                    plan.scenario_name
                ));
            }
        }
        let Some(header) = self.header.as_ref() else {
            return NextAnswer::Refused("a `# next:` request before the header".into());
        };
        let rows = self.group_rows(header, stylus, group, upto);
        let located = self.located.get(stylus).and_then(|reply| {
            three(reply.trim().trim_start_matches('(').trim_end_matches(')'))
                .map(|c| c * header.unit.metres())
        });
        plan.answer(stylus, group, &rows, located)
    }

    /// The flange poses of the recorded rows of `stylus`'s group `group` with `seq` up
    /// to `upto`, in `seq` order.
    fn group_rows(
        &self,
        header: &Header,
        stylus: &str,
        group: &str,
        upto: u64,
    ) -> Vec<(Vec3, Mat3)> {
        let mut seqs: Vec<&u64> = self.rows.keys().filter(|s| **s <= upto).collect();
        seqs.sort();
        seqs.into_iter()
            .filter_map(|s| {
                let text = &self.rows[s];
                let f = header.split(text);
                let field = |i: usize| f.get(i).map_or("", |x| x.trim());
                if field(header.stylus) != stylus || field(header.group) != group {
                    return None;
                }
                check_row(&self.comments, header, None, text)
                    .ok()
                    .map(|r| (r.position, r.rotation))
            })
            .collect()
    }

    /// The controller of the run (`target=` of its `# tcpcal-program:` line; UR when
    /// it names none).
    fn target(&self) -> Target {
        self.program_item("target")
            .and_then(Target::by_name)
            .unwrap_or(Target::UrScript)
    }

    /// Item `key=` of the run's `# tcpcal-program:` line.
    fn program_item(&self, key: &str) -> Option<&str> {
        self.comments.iter().find_map(|c| {
            c.trim()
                .strip_prefix('#')
                .and_then(|b| b.trim().strip_prefix("tcpcal-program:"))
                .and_then(|b| item(b, key))
        })
    }
}
