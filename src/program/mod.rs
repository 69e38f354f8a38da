//! Robot programs generated from a scenario (`tcpcal program`): the scenario's
//! procedure run on a UR, KUKA or ABB controller, each trigger captured the
//! controller's own way and reported in the recorder protocol v1 (the touch-log format,
//! line by line).
//!
//! - [`targets`]: the planned moves, from the simulator's own functions;
//! - [`units`]: every controller's units and conventions;
//! - [`locate`]: the locating fit the recorder answers with;
//! - [`urscript`], [`krl`], [`rapid`]: the generators (`urscript_plan.rs`: URScript's
//!   planned mode, `program --plan`);
//! - [`krl_dat`]: the reader of a KUKA data list's captured poses.

pub mod krl;
pub mod krl_dat;
pub mod locate;
pub mod rapid;
pub mod targets;
pub mod units;
pub mod urscript;
mod urscript_plan;

use crate::math::{Vec3, to_mm};
use targets::ProgramPlan;
use units::Target;

/// How a program reports its touches.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Transport {
    /// A TCP socket to the recorder (UR sockets, KUKA EthernetKRL, ABB socket messaging).
    Socket,
    /// A CSV file written on the controller (ABB, `Open "HOME:…"`): directly a touch log.
    File,
    /// The captured poses kept in the program's data list (KUKA `.dat`), read back by
    /// `tcpcal import-krl-dat`.
    Datalist,
}

impl Transport {
    /// The name `--transport` takes.
    pub fn name(self) -> &'static str {
        match self {
            Transport::Socket => "socket",
            Transport::File => "file",
            Transport::Datalist => "datalist",
        }
    }

    /// The transport called `name`.
    pub fn by_name(name: &str) -> Option<Self> {
        [Transport::Socket, Transport::File, Transport::Datalist]
            .into_iter()
            .find(|t| t.name() == name)
    }

    /// The default of `target`: the one that needs no option on the controller
    /// (UR sockets, KUKA's data list, ABB's file).
    pub fn default_for(target: Target) -> Self {
        match target {
            Target::UrScript => Transport::Socket,
            Target::Krl => Transport::Datalist,
            Target::Rapid => Transport::File,
        }
    }

    /// Whether `target` can use this transport.
    pub fn supported_by(self, target: Target) -> bool {
        matches!(
            (target, self),
            (_, Transport::Socket)
                | (Target::Krl, Transport::Datalist)
                | (Target::Rapid, Transport::File)
        )
    }
}

/// One stylus as the program knows it.
#[derive(Debug, Clone, PartialEq)]
pub struct ProgramStylus {
    /// Its name.
    pub name: String,
    /// Nominal ball centre in the flange frame (the tool file's), metres.
    pub tcp: Vec3,
    /// Ball radius, metres.
    pub ball_radius: f64,
}

/// Everything a generator writes: the plan and what the header and protocol name.
#[derive(Debug, Clone, PartialEq)]
pub struct ProgramSpec {
    /// The planned moves.
    pub plan: ProgramPlan,
    /// The controller.
    pub target: Target,
    /// How touches are reported.
    pub transport: Transport,
    /// The scenario's name.
    pub scenario_name: String,
    /// The scenario file as given.
    pub scenario_path: String,
    /// A hash of the scenario's text (16 hex digits).
    pub scenario_hash: String,
    /// The protocol's run id: fixed when the program was generated.
    pub run_id: String,
    /// The recorder's host.
    pub host: String,
    /// The recorder's port.
    pub port: u16,
    /// The styli, in the plan's order of first appearance.
    pub styli: Vec<ProgramStylus>,
    /// The sphere radius, metres.
    pub sphere_radius: f64,
    /// The bound on the located centre's distance from the planned one, metres.
    pub max_shift: f64,
    /// `Some(max_touches)`: the pattern's groups are planned by the recorder
    /// (`program --plan`), each at most this many touches; `None`: the fixed pattern.
    pub planned_max: Option<usize>,
}

impl ProgramSpec {
    /// The tcpcal version.
    pub fn version() -> &'static str {
        env!("CARGO_PKG_VERSION")
    }

    /// The comment lines the program sends first (protocol item 1), without the line
    /// ends.
    pub fn preamble(&self) -> Vec<String> {
        let radii = std::iter::once(format!(
            "sphere_radius_mm={}",
            units::num(to_mm(self.sphere_radius))
        ))
        .chain(self.styli.iter().map(|s| {
            format!(
                "ball_radius_mm.{}={}",
                s.name,
                units::num(to_mm(s.ball_radius))
            )
        }))
        .collect::<Vec<_>>()
        .join(", ");
        vec![
            format!(
                "# tcpcal-program: version={} scenario={} target={} run={}",
                Self::version(),
                self.scenario_name,
                self.target.name(),
                self.run_id
            ),
            format!("# expected_touches={}", self.touch_capacity()),
            format!("# {radii}"),
        ]
    }

    /// The `# locate:` line of stylus `name` (protocol item 4).
    pub fn locate_line(&self, name: &str) -> String {
        let tcp = self
            .styli
            .iter()
            .find(|s| s.name == name)
            .map_or(Vec3::zeros(), |s| s.tcp);
        let mm3 = |v: &Vec3| units::join(&[to_mm(v.x), to_mm(v.y), to_mm(v.z)], ",");
        format!(
            "# locate: stylus={name} tcp_mm={} nominal_mm={} max_shift_mm={}",
            mm3(&tcp),
            mm3(&self.plan.sphere_center),
            units::num(to_mm(self.max_shift))
        )
    }

    /// The touches the program announces: every planned touch, or with planned groups
    /// the most they can take (locating touches plus `max_touches` per planned group).
    pub fn touch_capacity(&self) -> usize {
        match self.planned_max {
            None => self.plan.touch_count(),
            Some(max) => self
                .plan
                .groups
                .iter()
                .map(|g| if g.locate { g.moves.len() } else { max })
                .sum(),
        }
    }

    /// The `# next:` line of planned group `label` of stylus `name` (planned mode).
    pub fn next_line(&self, name: &str, label: &str) -> String {
        format!("# next: stylus={name} group={label}")
    }

    /// Whether the plan has a locating stage.
    pub fn locates(&self) -> bool {
        self.plan.groups.iter().any(|g| g.locate)
    }

    /// `(seq, group index, move index)` of every touch in order, `seq` from 1.
    pub fn touches(&self) -> Vec<(usize, usize, usize)> {
        let mut out = Vec::with_capacity(self.plan.touch_count());
        for (g, group) in self.plan.groups.iter().enumerate() {
            for m in 0..group.moves.len() {
                out.push((out.len() + 1, g, m));
            }
        }
        out
    }

    /// The header comment lines of every program (what it does, version, scenario,
    /// checklist), without a comment marker.
    pub fn header_lines(&self, checklist: &[&str]) -> Vec<String> {
        let mut lines = vec![
            format!(
                "tcpcal program for {} ({}): runs the calibration procedure of scenario `{}`",
                self.target.name(),
                self.transport.name(),
                self.scenario_name
            ),
            format!(
                "({} touches in {} groups{}), captures the flange pose and joints at each probe trigger",
                self.plan.touch_count(),
                self.plan.groups.len(),
                if self.locates() {
                    ", a locating stage first"
                } else {
                    ""
                }
            ),
            match self.transport {
                Transport::Socket => format!(
                    "and sends them to `tcpcal record` at {}:{} (recorder protocol v1).",
                    self.host, self.port
                ),
                Transport::File => "and writes them to a touch-log CSV on the controller.".into(),
                Transport::Datalist => {
                    "and keeps them in the data list (read it back with `tcpcal import-krl-dat`).".into()
                }
            },
            format!("Generated by tcpcal {}.", Self::version()),
            format!(
                "Scenario: {} (FNV-1a hash {}), run id {}.",
                self.scenario_path, self.scenario_hash, self.run_id
            ),
            "GENERATED AND TESTED AGAINST A SIMULATED CLIENT ONLY: not yet run on a physical controller."
                .into(),
            "Before running, check on the pendant:".into(),
        ];
        lines.extend(checklist.iter().map(|c| format!("  - {c}")));
        lines
    }
}
