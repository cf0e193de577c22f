//! `bpmg synth`: render a scripted sequence of behaviour requests, steering goals or a path
//! to follow at 60 fps into a BVH or GLB file on the input skeleton.

use std::path::PathBuf;
use std::sync::Arc;

use anyhow::{Context as _, bail};
use bpmg_core::graph::{BuildConfig, BuildError, Connectivity, GraphBuilder, ThresholdRange};
use bpmg_core::runtime::{
    BlendMode, Character, CharacterConfig, Gaits, ScriptEntry, Steer, SteerScript, parse_script,
    parse_steer_script,
};
use bpmg_core::{Clip, MotionSet, Segmentation};

/// Frame rate of the synthesised motion (the graphs' rate).
const FPS: f32 = 60.0;

/// Which graphs drive the character.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum SynthMethod {
    /// Body part motion graphs (the paper's four parts).
    Bpmg,
    /// The standard (whole-body) motion graph.
    Smg,
    /// Motion matching (no graph: a feature database searched every 0.1 s and on requests).
    Mm,
}

/// What a default threshold asks of every behaviour.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum ConnectivityChoice {
    /// At least the coverage floor of its frames in every part graph it plays in.
    Covered,
    /// The paper's: at least one frame in every part graph it plays in.
    AnyFrame,
}

impl ConnectivityChoice {
    /// The builder's connectivity.
    #[must_use]
    pub fn connectivity(self) -> Connectivity {
        match self {
            ConnectivityChoice::Covered => Connectivity::Covered,
            ConnectivityChoice::AnyFrame => Connectivity::AnyFrame,
        }
    }
}

/// Arguments of `bpmg synth`.
#[derive(Debug, clap::Args)]
pub struct SynthArgs {
    /// Data folder of BVH/glTF clips (optionally with behaviours.toml). Default: the embedded
    /// assets/locomotion, or with `--steer` / `--path` the steerable assets/turning.
    #[arg(long)]
    pub data: Option<PathBuf>,
    /// Which graphs drive the character.
    #[arg(long, value_enum, default_value_t = SynthMethod::Bpmg)]
    pub method: SynthMethod,
    /// Requests as `behaviour@seconds` or, for some parts only, `behaviour:part+part@seconds`
    /// (part names, or `arms`, `upper`), comma-separated; the first one is the start behaviour.
    /// Default (with `--steer` or `--path`): start in the slowest gait.
    #[arg(long)]
    pub script: Option<String>,
    /// Steer: comma-separated `DEGREES@SECONDS` (a heading from the facing at the start,
    /// positive left) and `speed=VALUE@SECONDS` (metres per second — in the data's unit where it
    /// says, else on a body of 1.75 m, as `--path` — or a gait's name), e.g.
    /// `0@0,90@2,speed=3.5@4,-90@6`. The speed starts at the start behaviour's.
    #[arg(long, conflicts_with = "path")]
    pub steer: Option<String>,
    /// Follow a path at the start behaviour's speed: `circle:R` (a circle of R metres' radius,
    /// turning left) or `eight:R` (a figure eight of two R-metre loops), placed where the
    /// character stands; metres in the data's unit where it says (ASF, the manifest's
    /// `metres_per_unit`), else on a body of 1.75 m.
    #[arg(long)]
    pub path: Option<String>,
    /// Length of the output in seconds.
    #[arg(long, default_value_t = 8.0)]
    pub duration: f32,
    /// Candidate threshold on the window distance, as a fraction of rest height. Default: the
    /// lowest threshold at which the method's graphs cover every behaviour (at least the
    /// coverage floor of its frames in every part graph it plays in).
    #[arg(long)]
    pub threshold: Option<f32>,
    /// What the default threshold asks of every behaviour: `covered` (the coverage floor of its
    /// frames in every part it plays in) or `any-frame` (the paper's connectivity: one frame).
    #[arg(long, value_enum, default_value_t = ConnectivityChoice::Covered)]
    pub connectivity: ConnectivityChoice,
    /// Coverage floor.
    #[command(flatten)]
    pub coverage: super::CoverageArgs,
    /// Output file: `.bvh` or `.glb` (with `--onto`, `.glb`: the character with the motion).
    #[arg(short = 'o', long)]
    pub output: PathBuf,
    /// The user's own character to retarget the motion onto.
    #[command(flatten)]
    pub onto: super::onto::OntoArgs,
    /// How jumps are blended: `inertialize` (default) or `crossfade` (the paper's).
    #[arg(long, default_value = "inertialize", value_parser = parse_blend)]
    pub blend: BlendMode,
    /// Half-life of the inertialization spring, seconds.
    #[arg(long, default_value_t = 0.1)]
    pub halflife: f32,
    /// Fewest frames between two jumps of a part on a transition path (1: no dwell; the blend
    /// window, 10, is the value to try).
    #[arg(long, default_value_t = 1)]
    pub dwell: u32,
    /// Time window of loop plans, frames (0: a loop's parts leave and arrive together).
    #[arg(long, default_value_t = 0)]
    pub loop_window: u32,
}

/// Parses `--blend`.
pub fn parse_blend(s: &str) -> Result<BlendMode, String> {
    BlendMode::from_key(s).ok_or_else(|| format!("`{s}` is not a blend mode (crossfade, inertialize)"))
}

/// Runs `bpmg synth`.
pub fn run(args: &SynthArgs) -> anyhow::Result<()> {
    if !(args.duration.is_finite() && args.duration > 0.0 && args.duration <= 3600.0) {
        bail!("--duration {} must be between 0 and 3600 seconds", args.duration);
    }
    let ext = args.output.extension().and_then(|e| e.to_str()).map(str::to_ascii_lowercase);
    if !matches!(ext.as_deref(), Some("bvh" | "glb")) {
        bail!("{}: the output must end in .bvh or .glb", args.output.display());
    }
    if args.onto.onto.is_some() && ext.as_deref() != Some("glb") {
        bail!("{}: with --onto the output is the character's .glb", args.output.display());
    }
    let steered = args.steer.is_some() || args.path.is_some();
    let data = args.data.clone().unwrap_or_else(|| {
        if steered { super::default_steering_data_dir() } else { super::default_data_dir() }
    });
    let loaded = MotionSet::load_dir(&data).with_context(|| format!("loading {}", data.display()))?;
    let set = loaded.set.resampled(FPS);
    let mut steering = SynthSteer::from_args(args, &set)?;
    let script = match (&args.script, &steering) {
        (Some(s), _) => parse_script(s).context("--script")?,
        (None, Some(st)) => vec![ScriptEntry { behaviour: st.start.clone(), time_s: 0.0, parts: Vec::new() }],
        (None, None) => bail!("give --script, --steer or --path"),
    };
    for (index, e) in script.iter().enumerate() {
        let name = &e.behaviour;
        if set.behaviour_index(name).is_none() {
            bail!(
                "unknown behaviour `{name}` in the script (entry {index}); known behaviours: {}",
                set.behaviours().join(", ")
            );
        }
    }
    if !script[0].parts.is_empty() {
        bail!("--script: entry 0 starts the whole body; it cannot name parts (`{}@…`)", script[0].behaviour);
    }
    if !(args.halflife.is_finite() && args.halflife > 0.0) {
        bail!("--halflife {} must be a positive number of seconds", args.halflife);
    }
    if args.method == SynthMethod::Mm {
        if let Some((index, _)) = script.iter().enumerate().find(|(_, e)| !e.parts.is_empty()) {
            bail!(
                "--script: entry {index} requests some parts; motion matching has no parts (use --method bpmg)"
            );
        }
        return synth_mm(args, set, &script, steering.as_mut(), ext.as_deref());
    }
    let segmentation = match args.method {
        SynthMethod::Bpmg => {
            Segmentation::paper(set.skeleton()).context("splitting the skeleton into parts")?
        }
        SynthMethod::Smg | SynthMethod::Mm => Segmentation::whole_body(set.skeleton()),
    };
    let config = args.coverage.apply(BuildConfig { fps: FPS, ..BuildConfig::default() });
    config.validate().context("invalid build parameters")?;
    let builder = GraphBuilder::new(&set, &segmentation)
        .config(config.clone())
        .connectivity(args.connectivity.connectivity());
    let built = match args.threshold {
        Some(threshold) => builder.threshold(threshold).build(),
        None => builder.lowest_connecting(ThresholdRange::for_data(&set, &segmentation, &config)).build(),
    };
    let graphs = match built {
        Err(BuildError::NotConnected { max }) => bail!(
            "no threshold up to {max:.3} (the data's distance bound) {} every behaviour of {}; pass --threshold{}",
            if args.connectivity == ConnectivityChoice::Covered { "covers" } else { "connects" },
            data.display(),
            if args.connectivity == ConnectivityChoice::Covered {
                " or a lower --coverage-floor, or --connectivity any-frame"
            } else {
                ""
            }
        ),
        built => built.context("building the graphs")?,
    };
    let coverage: Vec<String> = (0..graphs.behaviours().len())
        .filter_map(|b| {
            let (share, p) = graphs.coverage(b)?;
            Some(format!("{} {:.0} % ({})", graphs.behaviours()[b], 100.0 * share, graphs.part(p).part))
        })
        .collect();
    eprintln!(
        "threshold {:.3} ({} graph(s)); coverage, the lowest part's share of each behaviour: {}",
        graphs.config().threshold,
        graphs.parts().len(),
        coverage.join(", ")
    );
    super::warn_coverage_gaps("graphs", &graphs);
    let skeleton = set.skeleton().clone();
    let mut config =
        CharacterConfig { blend: args.blend, halflife_s: args.halflife, ..CharacterConfig::default() };
    config.search.min_dwell = args.dwell;
    config.loop_time_window = Some(args.loop_window);
    let mut character = Character::new(Arc::new(graphs), Arc::new(set), config, &script[0].behaviour)
        .context("placing the character")?;
    for (index, e) in script.iter().enumerate().filter(|(_, e)| !e.parts.is_empty()) {
        character
            .parts_named(&e.parts)
            .with_context(|| format!("--script: entry {index} (`{}`)", e.behaviour))?;
    }
    let clip = render(&mut character, &script, steering.as_mut(), args.duration)?;
    write(args, &skeleton, &clip, ext.as_deref())
}

/// What steers a synth run: a steering script or a path ([`SteerScript`]), and the behaviour
/// it starts in.
struct SynthSteer {
    /// The behaviour to start in (the script's first, else the slowest gait).
    start: String,
    script: SteerScript,
}

impl SynthSteer {
    fn from_args(args: &SynthArgs, set: &MotionSet) -> anyhow::Result<Option<Self>> {
        if args.steer.is_none() && args.path.is_none() {
            return Ok(None);
        }
        let gaits = Gaits::measure(set);
        let start = match &args.script {
            Some(s) => parse_script(s).context("--script")?[0].behaviour.clone(),
            None => gaits
                .all()
                .first()
                .map(|g| set.behaviours()[g.0].clone())
                .context("the data has no behaviour that loops to steer in")?,
        };
        let speed = set.behaviour_index(&start).and_then(|b| gaits.speed_of(b)).unwrap_or(0.0);
        let (metres_per_unit, _) = set.metres_per_unit_or_assumed();
        let script = match &args.path {
            None => {
                let entries = match &args.steer {
                    Some(s) => parse_steer_script(s).map_err(anyhow::Error::msg).context("--steer")?,
                    None => Vec::new(),
                };
                SteerScript::from_entries(entries, &gaits, set.behaviours(), speed, metres_per_unit)
                    .map_err(anyhow::Error::msg)
                    .context("--steer")?
            }
            Some(spec) => SteerScript::parse_path(spec, metres_per_unit, speed)
                .map_err(anyhow::Error::msg)
                .context("--path")?,
        };
        Ok(Some(Self { start, script }))
    }

    /// The goal at `t` seconds for a body at `position` facing `facing`; `None` when it has not
    /// changed since the last call (a script between entries).
    fn goal(&mut self, t: f32, position: glam::Vec2, facing: f32) -> Option<Steer> {
        self.script.goal(t, position, facing)
    }
}

/// The root's ground position (x, z).
fn ground_of(pose: &bpmg_core::pose::Pose) -> glam::Vec2 {
    let t = pose.root_transform().translation;
    glam::Vec2::new(t.x, t.z)
}

/// Writes the synthesised clip as `.glb` or `.bvh`.
fn write(
    args: &SynthArgs,
    skeleton: &bpmg_core::Skeleton,
    clip: &Clip,
    ext: Option<&str>,
) -> anyhow::Result<()> {
    if args.onto.onto.is_some() {
        return super::onto::write(&args.onto, skeleton, clip, &args.output);
    }
    match ext {
        Some("glb") => bpmg_core::io::gltf::write_glb_file(&args.output, skeleton, clip)?,
        _ => bpmg_core::io::bvh::write_file(&args.output, skeleton, clip)?,
    }
    eprintln!("wrote {} ({} frames at {FPS} fps)", args.output.display(), clip.frames());
    Ok(())
}

/// `bpmg synth --method mm`: the script played by a motion-matching character.
fn synth_mm(
    args: &SynthArgs,
    set: MotionSet,
    script: &[ScriptEntry],
    mut steering: Option<&mut SynthSteer>,
    ext: Option<&str>,
) -> anyhow::Result<()> {
    use bpmg_core::matching::{Database, DatabaseConfig};
    use bpmg_core::runtime::{MatchingCharacter, MatchingConfig};
    let db =
        Database::build(&set, &DatabaseConfig::default()).context("building the motion-matching database")?;
    eprintln!("motion matching: {} rows", db.rows());
    let skeleton = set.skeleton().clone();
    let config = MatchingConfig { halflife_s: args.halflife, ..MatchingConfig::default() };
    let mut character = MatchingCharacter::new(Arc::new(db), Arc::new(set), config, &script[0].behaviour)
        .context("placing the character")?;
    let frames = (args.duration * FPS).round() as usize + 1;
    let mut recorder = bpmg_core::io::record::Recorder::new(&skeleton, FPS);
    let mut next = 0;
    for k in 0..frames {
        let t = k as f32 / FPS;
        while next < script.len() && script[next].time_s <= t + 1e-6 {
            let (name, at) = (&script[next].behaviour, script[next].time_s);
            if (next > 0 || steering.is_none())
                && let Err(e) = character.request(name)
            {
                eprintln!("warning: request `{name}` at {at} s: {e}");
            }
            next += 1;
        }
        if let Some(s) = steering.as_deref_mut()
            && let Some(goal) = s.goal(t, ground_of(character.pose()), character.facing())
        {
            character.set_steer(Some(goal));
        }
        if k > 0 {
            character.tick(1.0 / FPS);
        }
        recorder.push(character.pose());
    }
    let clip = recorder.finish("synth")?;
    write(args, &skeleton, &clip, ext)
}

/// Plays the script on `character` and records one frame per 1/60 s with
/// [`Recorder`](bpmg_core::io::record::Recorder): local rotations, and the motion root's world
/// transform seen from its parent's fixed frame (the ground alignment folded in), so the
/// exported world trajectory is the character's on every skeleton layout.
fn render(
    character: &mut Character,
    script: &[ScriptEntry],
    mut steering: Option<&mut SynthSteer>,
    duration_s: f32,
) -> anyhow::Result<Clip> {
    let skeleton = character.motion().skeleton().clone();
    let frames = (duration_s * FPS).round() as usize + 1;
    let mut recorder = bpmg_core::io::record::Recorder::new(&skeleton, FPS);
    let mut next = 0;
    for k in 0..frames {
        let t = k as f32 / FPS;
        while next < script.len() && script[next].time_s <= t + 1e-6 {
            let e = &script[next];
            let (name, at) = (&e.behaviour, e.time_s);
            let served = if next == 0 && steering.is_some() {
                // Steering starts in the first behaviour; a request there would pause the gait
                // choice.
                Ok(())
            } else if e.parts.is_empty() {
                character.request(name).map(|_| ())
            } else {
                character
                    .parts_named(&e.parts)
                    .and_then(|parts| character.request_parts(name, parts))
                    .map(|_| ())
            };
            if let Err(err) = served {
                // The character keeps playing; say so and go on with the script.
                let parts =
                    if e.parts.is_empty() { String::new() } else { format!(":{}", e.parts.join("+")) };
                eprintln!("warning: request `{name}{parts}` at {at} s (entry {next}): {err}");
            }
            next += 1;
        }
        if let Some(s) = steering.as_deref_mut()
            && let Some(goal) = s.goal(t, ground_of(character.pose()), character.facing())
        {
            character.set_steer(Some(goal));
        }
        if k > 0 {
            character.tick(1.0 / FPS);
        }
        recorder.push(character.pose());
    }
    Ok(recorder.finish("synth")?)
}
