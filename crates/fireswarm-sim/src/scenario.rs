//! Scenario files (TOML, SPEC §7): every section, its defaults, validation with the file and
//! key named, and the built-in scenarios.

use std::path::{Path, PathBuf};

use fireswarm_fire::{FireConfig, FireHistory, FireModel};
use schemars::JsonSchema;
use serde::{Deserialize, Serialize};

use crate::{
    draw::DrawConfig,
    error::{ConfigError, SimError},
    uav::UavConfig,
};

/// Built-in scenarios: name and TOML text.
pub const BUILTINS: &[(&str, &str)] = &[
    ("paper-3uav", include_str!("../../../scenarios/paper-3uav.toml")),
    ("paper-3uav-100m", include_str!("../../../scenarios/paper-3uav-100m.toml")),
    ("paper-5uav", include_str!("../../../scenarios/paper-5uav.toml")),
    ("scale-10uav", include_str!("../../../scenarios/scale-10uav.toml")),
    ("scale-20uav", include_str!("../../../scenarios/scale-20uav.toml")),
    ("wildfires-5uav", include_str!("../../../scenarios/wildfires-5uav.toml")),
    ("wildfires-10uav", include_str!("../../../scenarios/wildfires-10uav.toml")),
];

/// The fleet: its size, where it starts at `reset`, and the UAVs that differ from `[uav]`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields, default)]
pub struct FleetConfig {
    /// Number of UAVs. Default 3.
    #[schemars(range(min = 1, max = MAX_UAVS))]
    pub n_uavs: usize,
    /// Centre of the starting line, x, metres. Default 1400.
    pub start_x_m: f64,
    /// Centre of the starting line, y, metres. Default 2000.
    pub start_y_m: f64,
    /// Initial heading of every UAV, degrees counter-clockwise from +x. Default 0.
    pub heading_deg: f64,
    /// Initial speed, m/s. Default 18.
    pub speed_mps: f64,
    /// Spacing along the starting line (perpendicular to the heading), metres. Default 60.
    #[schemars(range(min = 0, max = MAX_DISTANCE_M))]
    pub spacing_m: f64,
    /// Uniform random offset of each start position in x and y, metres, drawn at `reset`
    /// from the episode seed. Default 20.
    #[schemars(range(min = 0, max = MAX_DISTANCE_M))]
    pub jitter_m: f64,
    /// UAVs that differ from `[uav]` (`[[fleet.uav]]` tables, one per UAV that does: its
    /// airframe's limits, sensing error and actuator fault), none by default. A UAV starts at
    /// `speed_mps` clamped into its own speed range.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    #[schemars(extend("default" = []))]
    pub uav: Vec<crate::airframes::UavEntry>,
}

impl Default for FleetConfig {
    fn default() -> Self {
        Self {
            n_uavs: 3,
            start_x_m: 1400.0,
            start_y_m: 2000.0,
            heading_deg: 0.0,
            speed_mps: 18.0,
            spacing_m: 60.0,
            jitter_m: 20.0,
            uav: Vec::new(),
        }
    }
}

/// The desired neighbour spacing `d_des`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(untagged, expecting = "expected a spacing in metres (a number), \"coverage\" or \"chord\"")]
pub enum DesiredSpacing {
    /// A fixed distance, metres.
    Fixed(f64),
    /// A rule by name.
    Rule(SpacingRule),
}

/// Named spacing rules.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, JsonSchema)]
#[serde(rename_all = "lowercase")]
pub enum SpacingRule {
    /// The chord of an equal N-partition of the current front: `2 R_eq sin(π/N)`,
    /// `R_eq = perimeter / 2π` (SPEC §4).
    Coverage,
    /// The spacing N points spread evenly by arc length along the current front actually
    /// have: the mean distance between consecutive ones, averaged over where the first sits
    /// ([`fireswarm_fire::FireHistory::equal_arc_chords_m`]). `coverage` on a circle; shorter
    /// on an elongated front, whose chords cut across it. Not in the paper or SPEC: opt-in.
    Chord,
}

/// Optional observation features (SPEC §4: off by default).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, JsonSchema)]
#[serde(rename_all = "lowercase")]
pub enum ObsFeature {
    /// `Phi` at the UAV as `sign(Phi) ln(1 + |Phi| / 25 m)` (see `env::PHI_OBS_SCALE_M`).
    Phi,
    /// `cos` and `sin` of the heading.
    Heading,
    /// `cos` and `sin` of the bearing to each other UAV, relative to the heading.
    Bearings,
    /// `cos` and `sin` of the heading relative to the front tangent, `heading - atan2(T_y,
    /// T_x)`: the same number wherever on the front a UAV is.
    #[serde(rename = "front_heading")]
    FrontHeading,
    /// The along-front offsets to the two ring neighbours (`i-1` and `i+1` by index):
    /// `(p_j - p_i) · T_i / d_des`, positive when `j` is ahead along the tangent. The paper's
    /// `d_ij` says how far a neighbour is, not whether it is ahead or behind, which is what a
    /// speed set-point must know to even the spacing.
    Gaps,
    /// `gaps` divided by `cos(π/N)` (N the UAVs in flight, at least 3): on a circle, N UAVs
    /// evenly spaced at the `coverage` chord are `d_des cos(π/N)` apart along the tangent, so
    /// that `gaps` reads 0.81 at the right spacing of 5 UAVs and 0.99 at that of 20; these read
    /// 1 at every N, for a policy that flies another fleet size than it trained with.
    #[serde(rename = "scaled_gaps")]
    ScaledGaps,
    /// The shares of the front between the UAV and its ring neighbours behind and ahead
    /// (along the front's longest loop, counter-clockwise), as `log2(1 + N share)` with N the
    /// UAVs in flight: 1 each when the fleet is evenly spread, at any N; 0 beside a UAV at the
    /// same place; `log2(1 + N)` across the rest of the front from the end of a bunch. A gap's
    /// length in the plane is blind to that: across an elongated fire it is short.
    #[serde(rename = "arc_gaps")]
    ArcGaps,
    /// `d_des / 500 m` (see `env::SPACING_OBS_SCALE_M`): the formation's scale, which every
    /// other distance is divided by, for a policy that flies fleets of many sizes (closing a
    /// tenth of a 140 m gap asks less of the speed than a tenth of a 500 m one).
    Spacing,
}

/// Which other UAVs an observation's distances (and `bearings`) describe.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, JsonSchema)]
#[serde(rename_all = "lowercase")]
pub enum NeighbourObs {
    /// Every other UAV, in cyclic order `i+1, ..., i-1` (the paper's `d_ij`): `N - 1` values,
    /// so a learner is tied to the fleet size it trained with.
    All,
    /// The ring neighbours `i-1` and `i+1` only (the reward's `N_i`): two values at any fleet
    /// size, so a learner trained with N UAVs flies M (`fireswarm eval --set fleet.n_uavs=M`).
    Ring,
}

/// How each UAV's neighbours `N_i` (the reward's, the observation's ring, the metrics' pairs,
/// the geometric controller's) are chosen among the UAVs in flight.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize, JsonSchema)]
#[serde(rename_all = "lowercase")]
pub enum NeighbourRule {
    /// `i-1` and `i+1`, cyclic by index (the paper's): fixed for the episode, so a fleet that
    /// folds (two UAVs swapping places round the fire) keeps neighbours that are far apart.
    #[default]
    Index,
    /// The two UAVs beside `i` in the order of bearing from the burned area's centroid,
    /// re-linked every step (SPEC §4, opt-in).
    Angular,
    /// The two UAVs beside `i` along the front: ordered by where each one's nearest point of
    /// the front lies along it (its longest loop, counter-clockwise), re-linked every step;
    /// the geometric controller's speed rule and the spacing prior then even the shares of
    /// the front between neighbours instead of their distances in the plane (opt-in). On an
    /// elongated fire, UAVs on opposite flanks are near in the plane and far along the front.
    Along,
}

/// The frame of the heading correction `(a0, a1)` of the action.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, JsonSchema)]
#[serde(rename_all = "lowercase")]
pub enum ActionFrame {
    /// World axes, as in paper eq. 9: `phi_d = atan2(U T_y + a1, U T_x + a0)`.
    World,
    /// Along the front tangent `T` and the outward normal `n` at the UAV: the world correction
    /// is `a0 T + a1 n` (its length capped at √2, the world frame's largest), so that one
    /// number steers toward or away from the front wherever the UAV is on it. Not in the
    /// paper; a policy in the world frame must rotate its output by the tangent's angle.
    Front,
}

/// What a pair of UAVs closer than `d_collision_m` does (SPEC §4: the paper has no collision
/// rule).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, JsonSchema)]
#[serde(rename_all = "lowercase")]
pub enum CollisionRule {
    /// A near miss: counted and reported, the episode goes on.
    Count,
    /// The episode ends (terminated) with a `collision` event.
    Terminate,
}

/// How hard the safety shield (`env.shield_m`) acts (`shield::shield_push`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, JsonSchema)]
#[serde(rename_all = "lowercase")]
pub enum ShieldRule {
    /// The push grows linearly from 0 at the radius to its full strength at contact; the
    /// policy's gains are kept.
    Push,
    /// The push acts on each pair's closest approach in the next few seconds at their present
    /// velocities (`shield::LOOKAHEAD_S`), is at full strength inside half the radius, and
    /// while it acts both low-level gains are at their maximum (the shield takes the loop: a
    /// UAV whose policy chose a slow speed response cannot brake in time otherwise).
    Firm,
}

/// The environment (SPEC §4).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields, default)]
pub struct EnvConfig {
    /// Length of one environment step (one action), seconds. Default 1.
    #[schemars(extend("exclusiveMinimum" = 0))]
    pub dt_s: f64,
    /// Integration sub-steps per environment step (the controller runs at each). Default 2.
    #[schemars(range(min = 1, max = MAX_SUBSTEPS))]
    pub substeps: usize,
    /// Fire time at which episodes start, seconds after ignition. Default 300.
    #[schemars(range(min = 0))]
    pub start_s: f64,
    /// Episode length, seconds (then truncated). Default 600.
    #[schemars(extend("exclusiveMinimum" = 0), range(max = MAX_DURATION_S))]
    pub duration_s: f64,
    /// Desired neighbour spacing: metres, or `"coverage"`. Default 100.
    pub d_des: DesiredSpacing,
    /// Two UAVs closer than this are a near miss (counted in every episode's metrics), metres.
    /// Default 5.
    #[schemars(range(min = 0))]
    pub d_collision_m: f64,
    /// What a near miss does: `"count"` (default) or `"terminate"` the episode.
    pub on_collision: CollisionRule,
    /// Frame of the heading correction: `"world"` (default, the paper's) or `"front"`.
    pub action_frame: ActionFrame,
    /// Safety shield radius, metres: before the planner, every other UAV closer than this
    /// pushes a UAV's speed set-point away from it along the front and, when one overtakes
    /// another, the one behind outward (`shield::shield_push`), whatever the policy. Not in the
    /// paper; 0 turns it off. Default 0.
    #[schemars(range(min = 0))]
    pub shield_m: f64,
    /// How hard the shield acts: `"push"` (default) or `"firm"` (`ShieldRule`).
    pub shield_rule: ShieldRule,
    /// Tracking prior, metres: when > 0, the geometric controller's pull onto the front,
    /// `-clamp(Phi / track_prior_m, -1, 1) n` (`env::tracking_pull`), is added to every
    /// heading correction, so that a policy that outputs nothing tracks like the controller
    /// and a learner learns a residual on it. Not in the paper; 0 turns it off. Default 0.
    #[schemars(range(min = 0))]
    pub track_prior_m: f64,
    /// Spacing prior, a gain: when > 0, the geometric controller's speed rule times this gain,
    /// `-spacing_prior * sum_j (d_ij / d_des - 1) ((p_i - p_j) · T_i) / d_ij` over the ring
    /// neighbours (`env::spacing_push`), is added to every speed set-point (action units), so
    /// that a policy that outputs nothing spaces like the controller and a learner learns a
    /// residual on it. Not in the paper; 0 turns it off. Default 0.
    #[schemars(range(min = 0))]
    pub spacing_prior: f64,
    /// Collision avoidance look-ahead, seconds: before each step every UAV's commands are
    /// flown this far ahead, and a pair predicted to come closer than `avoid_floor_m` gets
    /// evasive commands (`avoid::Avoidance`), whatever the policy. Not in the paper; 0 turns it
    /// off. Default 0.
    #[schemars(range(min = 0, max = MAX_AVOID_HORIZON_S))]
    pub avoid_horizon_s: f64,
    /// Predicted separation the avoidance keeps, metres. Default 15.
    #[schemars(range(min = 0))]
    pub avoid_floor_m: f64,
    /// Extra observation features. Default none.
    pub extra_obs: Vec<ObsFeature>,
    /// Which other UAVs the observation's distances and `bearings` describe: `"all"`
    /// (default, the paper's) or `"ring"` (the two ring neighbours: a size independent of N).
    pub neighbour_obs: NeighbourObs,
    /// How the neighbours `N_i` are chosen: `"index"` (default, the paper's `i-1, i+1`) or
    /// `"angular"` (the two beside `i` around the fire's centroid, every step) or `"along"`
    /// (the two beside `i` along the front, every step, spaced by their shares of it).
    pub neighbours: NeighbourRule,
}

impl Default for EnvConfig {
    fn default() -> Self {
        Self {
            dt_s: 1.0,
            substeps: 2,
            start_s: 300.0,
            duration_s: 600.0,
            d_des: DesiredSpacing::Fixed(100.0),
            d_collision_m: 5.0,
            on_collision: CollisionRule::Count,
            action_frame: ActionFrame::World,
            shield_m: 0.0,
            shield_rule: ShieldRule::Push,
            track_prior_m: 0.0,
            spacing_prior: 0.0,
            avoid_horizon_s: 0.0,
            avoid_floor_m: 15.0,
            extra_obs: Vec::new(),
            neighbour_obs: NeighbourObs::All,
            neighbours: NeighbourRule::Index,
        }
    }
}

impl EnvConfig {
    /// The times an episode covers, seconds of fire time: `(start, end)`.
    pub fn window(&self) -> crate::draw::Window {
        (self.start_s, self.start_s + self.duration_s)
    }

    /// Steps in an episode.
    pub fn max_steps(&self) -> usize {
        (self.duration_s / self.dt_s).round() as usize
    }

    /// Integration sub-steps the collision avoidance flies ahead (0: off).
    pub fn avoid_substeps(&self) -> usize {
        (self.avoid_horizon_s / (self.dt_s / self.substeps as f64)).ceil() as usize
    }
}

/// Reward weights of paper eq. 10 (SPEC §4), in the paper's units: distances in metres.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields, default)]
pub struct RewardConfig {
    /// Weight of `|Phi|`, per metre. Default 20.
    #[schemars(range(min = 0))]
    pub g1: f64,
    /// Weight of the heading and speed tracking error. Default 20.
    #[schemars(range(min = 0))]
    pub g2: f64,
    /// Weight of the spacing error `sum_{j in N_i} |d_ij - d_des|`, per metre. Default 20.
    #[schemars(range(min = 0))]
    pub g3: f64,
    /// Penalty for a step over burned ground. Default 100.
    #[schemars(range(min = 0))]
    pub c_burned: f64,
    /// Weight of the evenness term `|d_{i,i-1} - d_{i,i+1}|`, per metre: not in paper eq. 10,
    /// and never read from a scenario file. Learning only (`train.evenness` sets it): where
    /// both ring gaps are shorter than `d_des` (or both longer), eq. 10's spacing term pays
    /// the same wherever the UAV sits between its neighbours, and this term pays it to sit
    /// midway. 0 (the paper's reward) everywhere else.
    #[serde(skip)]
    #[schemars(skip)]
    pub g_even: f64,
}

impl Default for RewardConfig {
    fn default() -> Self {
        Self { g1: 20.0, g2: 20.0, g3: 20.0, c_burned: 100.0, g_even: 0.0 }
    }
}

/// How the M UAVs of an evaluation get networks from a run's learners (trained with N UAVs;
/// M may differ when the observation does not depend on the fleet size, `env.neighbour_obs =
/// "ring"`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, JsonSchema)]
#[serde(rename_all = "lowercase")]
pub enum Assign {
    /// UAV `k` flies learner `k mod N` (at M = N every UAV its own).
    Cyclic,
    /// Every UAV flies the mean of the learners' parameters: the global model of federated
    /// learners whose every tensor is averaged (`federation.scope = "all"`); for learners that
    /// share only some heads, or none, the mean of networks trained apart, which need not fly.
    Mean,
}

/// Evaluation episodes and their metrics.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields, default)]
pub struct EvalConfig {
    /// Evaluation episodes per run. Default 5.
    #[schemars(range(min = 1))]
    pub episodes: usize,
    /// Fraction of the episode, at its end, over which spacing and tracking are averaged.
    /// Default 0.1 (SPEC §4).
    #[schemars(extend("exclusiveMinimum" = 0), range(max = 1))]
    pub window_fraction: f64,
    /// A front point counts as covered when a UAV is this close, metres. Default 100.
    #[schemars(range(min = 0))]
    pub coverage_radius_m: f64,
    /// How the evaluated UAVs get networks from the run's learners: `"cyclic"` (default) or
    /// `"mean"` (`Assign`). A shared learner (`--method shared`) is one network for all.
    pub assign: Assign,
}

impl Default for EvalConfig {
    fn default() -> Self {
        Self { episodes: 5, window_fraction: 0.1, coverage_radius_m: 100.0, assign: Assign::Cyclic }
    }
}

/// Gains of the non-learning geometric controller.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields, default)]
pub struct GeometricConfig {
    /// Distance from the front at which the steering correction saturates, metres.
    /// Default 50.
    #[schemars(extend("exclusiveMinimum" = 0))]
    pub track_scale_m: f64,
    /// Speed change per unit of spacing error, as a fraction of the speed range. Default 1.
    #[schemars(range(min = 0))]
    pub spacing_gain: f64,
    /// Any other UAV closer than this repels (heading and speed), whether a neighbour or not:
    /// the spacing term alone only keeps ring neighbours apart, and a large fleet arriving at
    /// one point of the front would collide. Metres. Default 40.
    #[schemars(range(min = 0))]
    pub separation_m: f64,
}

impl Default for GeometricConfig {
    fn default() -> Self {
        Self { track_scale_m: 50.0, spacing_gain: 1.0, separation_m: 40.0 }
    }
}

/// A scenario file: every section optional.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct ScenarioConfig {
    /// Name used in run folders and reports. Default: the file stem.
    #[serde(default)]
    pub name: Option<String>,
    /// The fire (see `fireswarm_fire::FireConfig`).
    #[serde(default)]
    pub fire: FireConfig,
    /// Starting positions.
    #[serde(default)]
    pub fleet: FleetConfig,
    /// UAV limits.
    #[serde(default)]
    pub uav: UavConfig,
    /// Environment.
    #[serde(default)]
    pub env: EnvConfig,
    /// Reward weights.
    #[serde(default)]
    pub reward: RewardConfig,
    /// Evaluation.
    #[serde(default)]
    pub eval: EvalConfig,
    /// Geometric controller.
    #[serde(default)]
    pub geometric: GeometricConfig,
    /// A distribution of fires and fleet starts, one drawn per episode on the grid, numerics
    /// and fuel of `[fire]` (which then gives no `spread`, `ignition` or `wind_shifts`: they
    /// are drawn). Default none: every episode flies the `[fire]` above.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub draw: Option<DrawConfig>,
    /// UAVs that join or leave mid-episode (`[[roster]]` tables, one per UAV that does; the
    /// ring, `d_des` and the metrics follow those in flight). Default none:
    /// every UAV flies the whole episode.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub roster: Vec<crate::roster::RosterEntry>,
}

/// A validated scenario, ready to build a fire history and environments from.
#[derive(Debug, Clone)]
pub struct Scenario {
    /// Name.
    pub name: String,
    /// Where it came from: a path or `builtin:NAME`.
    pub origin: String,
    /// The configuration with every default written out.
    pub config: ScenarioConfig,
    /// The validated fire.
    pub fire: FireModel,
}

/// A scenario's text and where it came from, before anything is parsed.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Source {
    /// The TOML text.
    pub text: String,
    /// A path, or `builtin:NAME`: what errors name.
    pub origin: String,
    /// The name when the file gives none (its stem).
    pub default_name: String,
    /// Where relative raster paths start.
    pub base_dir: PathBuf,
}

impl Source {
    /// A scenario file, or a built-in scenario when no file of that name exists.
    pub fn find(spec: &str) -> Result<Self, SimError> {
        let path = Path::new(spec);
        // A folder of that name (a run folder called after its scenario, say) is not a file:
        // fall through to the built-ins.
        if path.is_file() {
            let text = std::fs::read_to_string(path)
                .map_err(|source| SimError::Io { path: path.to_path_buf(), source })?;
            let default_name = path.file_stem().map(|s| s.to_string_lossy().into_owned()).unwrap_or_default();
            let base_dir = path.parent().map(Path::to_path_buf).unwrap_or_else(|| PathBuf::from("."));
            return Ok(Self { text, origin: path.display().to_string(), default_name, base_dir });
        }
        let (name, text) = builtin_text(spec)?;
        Ok(Self {
            text: text.to_string(),
            origin: format!("builtin:{name}"),
            default_name: name.to_string(),
            base_dir: PathBuf::from("."),
        })
    }

    /// The text as a TOML table with overrides `section.key=value` applied in order (the value
    /// is read as a TOML value, or as a string if it is not one), as the command line's
    /// `--set` gives them.
    pub fn table(&self, overrides: &[String]) -> Result<toml::Table, ConfigError> {
        let mut table: toml::Table = self.text.parse().map_err(|e: toml::de::Error| {
            ConfigError::new(&self.origin, "(syntax)", e.to_string().trim().to_string())
        })?;
        for o in overrides {
            apply_override(&mut table, o).map_err(|e| e.in_file("--set"))?;
        }
        Ok(table)
    }
}

impl Scenario {
    /// A scenario file, or a built-in scenario when no file of that name exists, with
    /// `key=value` overrides applied (see [`Source::table`]).
    pub fn load(spec: &str, overrides: &[String]) -> Result<Self, SimError> {
        let source = Source::find(spec)?;
        Ok(Self::from_table(source.table(overrides)?, &source)?)
    }

    /// A built-in scenario by name.
    pub fn builtin(name: &str) -> Result<Self, SimError> {
        Self::load(name, &[])
    }

    /// Parses and validates scenario text; `origin` names it in errors, `default_name` is used
    /// when the file has no `name`, `base_dir` resolves relative raster paths.
    pub fn from_toml(
        text: &str,
        origin: &str,
        default_name: &str,
        base_dir: &Path,
    ) -> Result<Self, SimError> {
        Self::from_toml_with(text, origin, default_name, base_dir, &[])
    }

    /// Like [`Scenario::from_toml`], with overrides applied first (see [`Source::table`]).
    pub fn from_toml_with(
        text: &str,
        origin: &str,
        default_name: &str,
        base_dir: &Path,
        overrides: &[String],
    ) -> Result<Self, SimError> {
        let source = Source {
            text: text.to_string(),
            origin: origin.to_string(),
            default_name: default_name.to_string(),
            base_dir: base_dir.to_path_buf(),
        };
        Ok(Self::from_table(source.table(overrides)?, &source)?)
    }

    /// Validates a scenario table read from `source` (with its overrides applied): every key
    /// is one of [`ScenarioConfig`]'s, every value in range.
    pub fn from_table(table: toml::Table, source: &Source) -> Result<Self, ConfigError> {
        let origin = source.origin.as_str();
        let mut config: ScenarioConfig = serde_path_to_error::deserialize(toml::Value::Table(table))
            .map_err(|e| {
                let key = e.path().to_string();
                let schema = serde_json::to_value(schemars::schema_for!(ScenarioConfig)).unwrap_or_default();
                let message = crate::expected::explain(&schema, &key, e.into_inner().message().trim());
                ConfigError::new(origin, if key == "." { "(top level)" } else { &key }, message)
            })?;
        let fire = config.fire.validate(&source.base_dir).map_err(|e| match e {
            fireswarm_fire::FireError::Config { key, reason } => ConfigError::new(origin, key, reason),
            other => ConfigError::new(origin, "fire.arrival", other.to_string()),
        })?;
        // With [draw], the grid's defaults only: [draw] refuses the keys it draws.
        config.fire = if config.draw.is_none() {
            config.fire.with_defaults()
        } else {
            config.fire.with_grid_defaults()
        };
        if let FireModel::Arrival { path, .. } = &fire {
            // The resolved file must find the raster from wherever it is written.
            config.fire.arrival = Some(std::fs::canonicalize(path).unwrap_or_else(|_| path.clone()));
        }
        if let Some(fireswarm_fire::FuelConfig::Raster { path }) = &mut config.fire.fuel {
            // Likewise for a fuel raster.
            let full = if path.is_absolute() { path.clone() } else { source.base_dir.join(&*path) };
            *path = std::fs::canonicalize(&full).unwrap_or(full);
        }
        validate_rest(&config, &fire).map_err(|e| e.in_file(origin))?;
        if let Some(draw) = &config.draw {
            draw.validate(&config.fire, &fire, config.env.window(), line_half_m(&config.fleet))
                .map_err(|e| e.in_file(origin))?;
        }
        let name = config.name.clone().unwrap_or_else(|| source.default_name.clone());
        config.name = Some(name.clone());
        Ok(Self { name, origin: origin.to_string(), config, fire })
    }

    /// The times an episode covers, seconds of fire time: `(start, end)`.
    pub fn window(&self) -> crate::draw::Window {
        self.config.env.window()
    }

    /// Whether every episode draws its own fire (`[draw]`).
    pub fn draws_fires(&self) -> bool {
        self.config.draw.is_some()
    }

    /// Snapshot times the environment needs: from the episode start to its end.
    pub fn history_times(&self) -> Vec<f64> {
        let env = &self.config.env;
        FireHistory::times(env.start_s, env.start_s + env.duration_s, self.config.fire.snapshot_s)
    }

    /// Computes the fire history of this scenario (done once; every episode shares it).
    pub fn fire_history(&self, progress: &mut dyn FnMut(f64)) -> FireHistory {
        FireHistory::compute(&self.fire, &self.history_times(), progress)
    }

    /// The resolved configuration as TOML.
    pub fn to_toml(&self) -> String {
        toml::to_string_pretty(&self.config).expect("a validated scenario serialises")
    }
}

/// Sets `a.b.c = value` in `table`, creating tables on the way.
fn builtin_text(name: &str) -> Result<(&'static str, &'static str), SimError> {
    BUILTINS.iter().copied().find(|(n, _)| *n == name).ok_or_else(|| {
        SimError::UnknownScenario(
            name.to_string(),
            BUILTINS.iter().map(|b| b.0).collect::<Vec<_>>().join(", "),
        )
    })
}

fn apply_override(table: &mut toml::Table, assignment: &str) -> Result<(), ConfigError> {
    let (key, raw) =
        assignment.split_once('=').ok_or_else(|| ConfigError::key(assignment, "expected KEY=VALUE"))?;
    let (key, raw) = (key.trim(), raw.trim());
    let value = match format!("v = {raw}").parse::<toml::Table>() {
        Ok(mut t) => t.remove("v").expect("just parsed"),
        Err(_) => toml::Value::String(raw.to_string()),
    };
    let parts: Vec<&str> = key.split('.').collect();
    if parts.iter().any(|p| p.is_empty()) {
        return Err(ConfigError::key(key, "empty key segment"));
    }
    let mut here = table;
    for (depth, part) in parts[..parts.len() - 1].iter().enumerate() {
        let entry = here.entry(part.to_string()).or_insert_with(|| toml::Value::Table(toml::Table::new()));
        here = entry
            .as_table_mut()
            .ok_or_else(|| ConfigError::key(parts[..=depth].join("."), "is a value, not a section"))?;
    }
    here.insert(parts[parts.len() - 1].to_string(), value);
    Ok(())
}

fn validate_rest(c: &ScenarioConfig, fire: &FireModel) -> Result<(), ConfigError> {
    fn positive(key: &'static str, v: f64) -> Result<(), ConfigError> {
        if v.is_finite() && v > 0.0 {
            Ok(())
        } else {
            Err(ConfigError::key(key, format!("must be a finite number > 0, got {v}")))
        }
    }
    fn non_negative(key: &'static str, v: f64) -> Result<(), ConfigError> {
        if v.is_finite() && v >= 0.0 {
            Ok(())
        } else {
            Err(ConfigError::key(key, format!("must be a finite number >= 0, got {v}")))
        }
    }
    let u = &c.uav;
    positive("uav.v_min_mps", u.v_min_mps)?;
    positive("uav.v_max_mps", u.v_max_mps)?;
    if u.v_max_mps <= u.v_min_mps {
        return Err(ConfigError::key("uav.v_max_mps", format!("must exceed v_min_mps = {}", u.v_min_mps)));
    }
    positive("uav.a_max_mps2", u.a_max_mps2)?;
    positive("uav.omega_max_radps", u.omega_max_radps)?;
    non_negative("uav.tangent_weight", u.tangent_weight)?;
    if !(0.0..1.0).contains(&u.gain_min) {
        return Err(ConfigError::key("uav.gain_min", format!("must be in [0, 1), got {}", u.gain_min)));
    }
    let f = &c.fleet;
    if !(1..=MAX_UAVS).contains(&f.n_uavs) {
        return Err(ConfigError::key(
            "fleet.n_uavs",
            format!("must be between 1 and {MAX_UAVS}, got {}", f.n_uavs),
        ));
    }
    crate::roster::validate(&c.roster, f.n_uavs)?;
    crate::airframes::validate(&f.uav, u, f.n_uavs)?;
    let grid = fire.grid();
    if !f.start_x_m.is_finite() || !f.start_y_m.is_finite() || !grid.contains(f.start_x_m, f.start_y_m) {
        return Err(ConfigError::key(
            "fleet.start_x_m",
            format!("start ({}, {}) is outside the fire grid", f.start_x_m, f.start_y_m),
        ));
    }
    if !f.heading_deg.is_finite() {
        return Err(ConfigError::key("fleet.heading_deg", "must be finite"));
    }
    if !(f.speed_mps >= u.v_min_mps && f.speed_mps <= u.v_max_mps) {
        return Err(ConfigError::key(
            "fleet.speed_mps",
            format!("must be within [v_min_mps, v_max_mps], got {}", f.speed_mps),
        ));
    }
    for (key, v) in [("fleet.spacing_m", f.spacing_m), ("fleet.jitter_m", f.jitter_m)] {
        non_negative(key, v)?;
        if v > MAX_DISTANCE_M {
            return Err(ConfigError::key(key, format!("must be at most {MAX_DISTANCE_M:e} m, got {v}")));
        }
    }
    let e = &c.env;
    positive("env.dt_s", e.dt_s)?;
    if !(1..=MAX_SUBSTEPS).contains(&e.substeps) {
        return Err(ConfigError::key(
            "env.substeps",
            format!("must be between 1 and {MAX_SUBSTEPS}, got {}", e.substeps),
        ));
    }
    non_negative("env.start_s", e.start_s)?;
    positive("env.duration_s", e.duration_s)?;
    if e.duration_s > MAX_DURATION_S {
        return Err(ConfigError::key(
            "env.duration_s",
            format!("must be at most {MAX_DURATION_S} s (a day), got {:e}", e.duration_s),
        ));
    }
    if e.max_steps() == 0 {
        return Err(ConfigError::key("env.duration_s", "must be at least one step (dt_s)"));
    }
    if e.max_steps() > MAX_STEPS {
        return Err(ConfigError::key(
            "env.duration_s",
            format!(
                "duration_s / dt_s = {} steps, more than the {MAX_STEPS} an episode may have",
                e.max_steps()
            ),
        ));
    }
    if let DesiredSpacing::Fixed(d) = e.d_des {
        if !(d.is_finite() && (1.0..=MAX_DISTANCE_M).contains(&d)) {
            return Err(ConfigError::key(
                "env.d_des",
                format!("must be between 1 and {MAX_DISTANCE_M:e} m, got {d}"),
            ));
        }
    }
    for (k, feature) in e.extra_obs.iter().enumerate() {
        if e.extra_obs[..k].contains(feature) {
            return Err(ConfigError::key("env.extra_obs", format!("lists {} twice", toml_name(feature))));
        }
    }
    non_negative("env.d_collision_m", e.d_collision_m)?;
    non_negative("env.shield_m", e.shield_m)?;
    non_negative("env.track_prior_m", e.track_prior_m)?;
    non_negative("env.spacing_prior", e.spacing_prior)?;
    non_negative("env.avoid_floor_m", e.avoid_floor_m)?;
    if !(e.avoid_horizon_s.is_finite() && (0.0..=MAX_AVOID_HORIZON_S).contains(&e.avoid_horizon_s)) {
        return Err(ConfigError::key(
            "env.avoid_horizon_s",
            format!("must be between 0 and {MAX_AVOID_HORIZON_S} s, got {}", e.avoid_horizon_s),
        ));
    }
    if e.avoid_substeps() > MAX_AVOID_SUBSTEPS {
        return Err(ConfigError::key(
            "env.avoid_horizon_s",
            format!(
                "{} s is {} integration sub-steps of dt_s / substeps, more than the {MAX_AVOID_SUBSTEPS} \
                 the avoidance may fly ahead",
                e.avoid_horizon_s,
                e.avoid_substeps()
            ),
        ));
    }
    let r = &c.reward;
    for (k, v) in
        [("reward.g1", r.g1), ("reward.g2", r.g2), ("reward.g3", r.g3), ("reward.c_burned", r.c_burned)]
    {
        non_negative(k, v)?;
    }
    let ev = &c.eval;
    if ev.episodes == 0 {
        return Err(ConfigError::key("eval.episodes", "must be >= 1"));
    }
    if !(ev.window_fraction > 0.0 && ev.window_fraction <= 1.0) {
        return Err(ConfigError::key(
            "eval.window_fraction",
            format!("must be in (0, 1], got {}", ev.window_fraction),
        ));
    }
    non_negative("eval.coverage_radius_m", ev.coverage_radius_m)?;
    positive("geometric.track_scale_m", c.geometric.track_scale_m)?;
    non_negative("geometric.spacing_gain", c.geometric.spacing_gain)?;
    non_negative("geometric.separation_m", c.geometric.separation_m)?;
    positive("fire.snapshot_s", c.fire.snapshot_s)?;
    // Solver steps to the end of the history: dt = cfl * cell / (|alpha_x| + |alpha_y|) <=
    // cfl * cell / max_rate (the solver's CFL step), so this is a lower bound on the work.
    let rate = match (&c.draw, fire) {
        (Some(draw), FireModel::Simulated { fuel, .. }) => Some(draw.max_rate_mps(fuel.as_ref())),
        _ => fire.max_rate_mps(),
    };
    if let (FireModel::Simulated { numerics, .. }, Some(rate)) = (fire, rate) {
        // The fastest the front can be anywhere at any time (wind shifts and fuels included).
        let steps = (e.start_s + e.duration_s) * rate / (numerics.cfl * grid.cell_m);
        if steps > MAX_SOLVER_STEPS {
            return Err(ConfigError::key(
                "fire.spread",
                format!(
                    "the fire solver would need more than {steps:.3e} steps to reach {} s (at most \
                     {MAX_SOLVER_STEPS:e}): spread rate {} m/s on {} m cells with cfl {}",
                    e.start_s + e.duration_s,
                    rate,
                    grid.cell_m,
                    numerics.cfl
                ),
            ));
        }
    }
    // The history holds one f32 per node and snapshot; the solver works on about six f64
    // arrays of the grid while it computes them.
    let snapshots = (e.duration_s / c.fire.snapshot_s).floor() + 2.0;
    let nodes = (grid.nx * grid.ny) as f64;
    // A fuel field adds one f64 per node.
    let fuel = if matches!(fire, FireModel::Simulated { fuel: Some(_), .. }) { 8.0 } else { 0.0 };
    crate::budget::check(&format!("a fire grid of {} x {} nodes", grid.nx, grid.ny), nodes * (52.0 + fuel))
        .map_err(|reason| ConfigError::key("fire.nx", reason))?;
    crate::budget::check(
        &format!("the fire history ({snapshots} snapshots of {} x {} nodes)", grid.nx, grid.ny),
        nodes * (4.0 * snapshots + 48.0),
    )
    .map_err(|reason| ConfigError::key("fire.snapshot_s", reason))?;
    if let Some(draw) = &c.draw {
        crate::budget::check(
            &format!(
                "a pool of {} fires ({snapshots} snapshots of {} x {} nodes each)",
                draw.pool, grid.nx, grid.ny
            ),
            draw.pool as f64 * nodes * 4.0 * snapshots,
        )
        .map_err(|reason| ConfigError::key("draw.pool", reason))?;
    }
    Ok(())
}

/// Half the fleet's starting line with its jitter, metres: how far a UAV starts from the
/// line's centre at most.
fn line_half_m(f: &FleetConfig) -> f64 {
    0.5 * f.n_uavs.saturating_sub(1) as f64 * f.spacing_m + f.jitter_m * std::f64::consts::SQRT_2
}

/// A value as a scenario file writes it (`"front_heading"` for `ObsFeature::FrontHeading`).
fn toml_name<T: Serialize>(value: &T) -> String {
    toml::Value::try_from(value).map_or_else(|_| "?".into(), |v| v.to_string())
}

/// Largest fleet.
pub const MAX_UAVS: usize = 10_000;
/// Largest distance setting (`env.d_des`, fleet spacing and jitter), metres.
pub const MAX_DISTANCE_M: f64 = 1e6;
/// Longest episode, seconds.
pub const MAX_DURATION_S: f64 = 86_400.0;
/// Most steps in an episode.
pub const MAX_STEPS: usize = 1_000_000;
/// Most level-set solver steps a fire history may take (the built-ins take a few hundred).
pub const MAX_SOLVER_STEPS: f64 = 1e5;
/// Most integration sub-steps per environment step.
pub const MAX_SUBSTEPS: usize = 1000;
/// Longest collision-avoidance look-ahead, seconds.
pub const MAX_AVOID_HORIZON_S: f64 = 60.0;
/// Most integration sub-steps the collision avoidance flies ahead.
pub const MAX_AVOID_SUBSTEPS: usize = 1000;

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn builtins_load_and_round_trip_through_their_resolved_toml() {
        for (name, _) in BUILTINS {
            let s = Scenario::builtin(name).unwrap();
            let again = Scenario::from_toml(&s.to_toml(), "resolved", "x", Path::new(".")).unwrap();
            assert_eq!(again.config, s.config, "{name}");
        }
    }

    #[test]
    fn errors_name_file_key_and_reason() {
        let err =
            |text: &str| Scenario::from_toml(text, "s.toml", "s", Path::new(".")).unwrap_err().to_string();
        let e = err("[fire]\ncell_m = -1.0");
        assert!(e.starts_with("s.toml: key `fire.cell_m`") && e.contains("> 0"), "{e}");
        let e = err("[env]\ndt = 1.0");
        assert!(e.contains("`env.dt`") && e.contains("unknown field `dt`"), "{e}");
        let e = err("[fleet]\nn_uavs = \"five\"");
        assert!(e.contains("fleet.n_uavs") && e.contains("invalid type"), "{e}");
        let e = err("[fire]\nignition = { x_m = -5.0, y_m = 10.0 }");
        assert!(e.contains("fire.ignition.x_m") && e.contains("outside"), "{e}");
        let e = err("[fire]\narrival = \"nope.asc\"");
        assert!(e.contains("fire.arrival") && e.contains("nope.asc"), "{e}");
        let e = err("[uav]\nv_min_mps = 30.0");
        assert!(e.contains("uav.v_max_mps"), "{e}");
        let e = err("[env\n");
        assert!(e.contains("(syntax)"), "{e}");
        assert!(Scenario::load("no-such-scenario", &[]).unwrap_err().to_string().contains("paper-3uav"));
        // A folder named like a built-in does not hide it.
        let dir = std::env::temp_dir().join(format!("fireswarm-scen-{}", std::process::id()));
        std::fs::create_dir_all(dir.join("paper-3uav")).unwrap();
        let cwd_spec = dir.join("paper-3uav");
        assert!(Scenario::load(cwd_spec.to_str().unwrap(), &[]).is_err(), "a folder path is not a scenario");
        std::fs::remove_dir_all(&dir).unwrap();
    }

    /// Inputs that once panicked or allocated without bound (issue 9) are refused up front.
    #[test]
    fn sizes_that_cannot_run_are_refused_before_allocating() {
        let err = |o: &[&str]| {
            let o: Vec<String> = o.iter().map(|s| s.to_string()).collect();
            Scenario::load("paper-3uav", &o).unwrap_err().to_string()
        };
        let e = err(&["env.duration_s=1e300"]);
        assert!(e.contains("`env.duration_s`") && e.contains("at most 86400"), "{e}");
        let e = err(&["env.duration_s=1e7"]);
        assert!(e.contains("`env.duration_s`"), "{e}");
        let e = err(&["env.dt_s=1e-6"]);
        assert!(e.contains("`env.duration_s`") && e.contains("steps"), "{e}");
        // 86 401 snapshots of 4e8 nodes: far beyond any machine's memory.
        let e = err(&["fire.nx=20000", "fire.ny=20000", "fire.snapshot_s=1", "env.duration_s=86400"]);
        assert!(e.contains("GiB") && e.contains("memory budget"), "{e}");
        // A fuel field is laid on the grid only when the fire is computed: a grid too large for
        // it is refused by the budget, not by running out of memory while validating.
        let fuel =
            "fire.fuel={ model = \"patches\", count = 4, radius_m = 100.0, low = 0.5, high = 1.5, seed = 0 }";
        let e = err(&["fire.nx=20000", "fire.ny=20000", fuel]);
        assert!(e.contains("memory budget"), "{e}");
    }

    #[test]
    fn overrides_set_nested_keys_and_are_validated() {
        let set = |o: &[&str]| {
            let o: Vec<String> = o.iter().map(|s| s.to_string()).collect();
            Scenario::load("paper-3uav", &o)
        };
        let s = set(&["fleet.n_uavs=4", "env.d_des=coverage", "fire.spread.wind_deg=90"]).unwrap();
        assert_eq!(s.config.fleet.n_uavs, 4);
        assert_eq!(s.config.env.d_des, DesiredSpacing::Rule(SpacingRule::Coverage));
        let wind = match s.config.fire.spread {
            Some(fireswarm_fire::SpreadConfig::Elliptical { wind_deg, .. }) => wind_deg,
            other => panic!("{other:?}"),
        };
        assert_eq!(wind, 90.0);
        let e = set(&["env.dt_s=-1"]).unwrap_err().to_string();
        assert!(e.contains("env.dt_s") && e.contains("> 0"), "{e}");
        let e = set(&["fleet.n_uavs=4.5"]).unwrap_err().to_string();
        assert!(e.contains("fleet.n_uavs"), "{e}");
        assert!(set(&["env.dt_s.x=1"]).unwrap_err().to_string().contains("not a section"));
        assert!(set(&["nonsense"]).unwrap_err().to_string().contains("KEY=VALUE"));
    }

    #[test]
    fn coverage_spacing_parses_by_name() {
        let s = Scenario::from_toml("[env]\nd_des = \"coverage\"", "s", "s", Path::new(".")).unwrap();
        assert_eq!(s.config.env.d_des, DesiredSpacing::Rule(SpacingRule::Coverage));
        let s = Scenario::from_toml("[env]\nd_des = \"chord\"", "s", "s", Path::new(".")).unwrap();
        assert_eq!(s.config.env.d_des, DesiredSpacing::Rule(SpacingRule::Chord));
        assert!(Scenario::from_toml("[env]\nd_des = \"even\"", "s", "s", Path::new(".")).is_err());
    }
}
