//! A steering goal that changes over time: a script of headings and speeds
//! ([`parse_steer_script`](super::steer::parse_steer_script)) or a path to follow, turned into
//! the [`Steer`] a character is given as it goes. `bpmg synth --steer / --path` and the viewer's
//! `--steer / --path` play the same scripts through it.

use glam::Vec2;

use super::steer::{Gaits, PathFollower, Steer, SteerEntry, SteerPath, SteerSpeed};

/// What the goal comes from.
#[derive(Clone, Debug, PartialEq)]
enum Source {
    /// Headings and speeds at times.
    Entries { entries: Vec<SteerEntry>, next: usize, heading_deg: f32 },
    /// A path, placed at the body's position and facing at the first goal; the follower's
    /// look-ahead is in file units.
    Path { path: SteerPath, lookahead: f32, follower: Option<PathFollower> },
}

/// A steering goal over time, for one character: call [`goal`](Self::goal) every tick with the
/// time and the body's ground position and facing, and give the character what it returns.
///
/// Headings of a script are degrees from the facing at the first call, positive to the left;
/// a `speed=VALUE` is metres per second (turned into file units with the data's
/// metres-per-unit), a `speed=NAME` a gait's measured speed. A path is laid down at the body's
/// position at the first call, its start ahead of it.
#[derive(Clone, Debug, PartialEq)]
pub struct SteerScript {
    source: Source,
    /// The goal's speed now, file units per second.
    speed: f32,
    /// Gait names and speeds (file units per second).
    gaits: Vec<(String, f32)>,
    metres_per_unit: f32,
    /// The facing at the first call.
    facing0: Option<f32>,
}

impl SteerScript {
    /// Plays `entries` (from [`parse_steer_script`](super::steer::parse_steer_script)) starting
    /// at `start_speed` (file units per second) until an entry sets another; `gaits` names the
    /// behaviours of `behaviours` (the motion set's names) a `speed=NAME` may pick.
    ///
    /// # Errors
    /// A message naming the entry whose gait is not one of `gaits`, or a `metres_per_unit`
    /// that is not a positive number.
    pub fn from_entries(
        entries: Vec<SteerEntry>,
        gaits: &Gaits,
        behaviours: &[String],
        start_speed: f32,
        metres_per_unit: f32,
    ) -> Result<Self, String> {
        if !(metres_per_unit.is_finite() && metres_per_unit > 0.0) {
            return Err(format!("metres per unit {metres_per_unit} is not a positive number"));
        }
        let gaits = named(gaits, behaviours);
        for (k, e) in entries.iter().enumerate() {
            if let SteerEntry::Speed { speed: SteerSpeed::Gait(name), .. } = e
                && !gaits.iter().any(|g| &g.0 == name)
            {
                return Err(format!(
                    "entry {k}: `{name}` is not a gait; gaits: {}",
                    gaits.iter().map(|g| g.0.as_str()).collect::<Vec<_>>().join(", ")
                ));
            }
        }
        Ok(Self {
            source: Source::Entries { entries, next: 0, heading_deg: 0.0 },
            speed: start_speed.max(0.0),
            gaits,
            metres_per_unit,
            facing0: None,
        })
    }

    /// Follows `path` (file units, its start at the origin heading +Z, as [`SteerPath::circle`]
    /// and [`SteerPath::figure_eight`] make it) at `speed` file units per second, aiming
    /// `lookahead` file units ahead; the path is placed at the body at the first call.
    #[must_use]
    pub fn follow(path: SteerPath, lookahead: f32, speed: f32) -> Self {
        Self {
            source: Source::Path { path, lookahead, follower: None },
            speed: speed.max(0.0),
            gaits: Vec::new(),
            metres_per_unit: 1.0,
            facing0: None,
        }
    }

    /// Follows the path `spec` names at `speed` file units per second: `circle:R` (a circle of
    /// R metres' radius, turning left) or `eight:R` (a figure eight of two R-metre loops), R in
    /// metres turned into file units with `metres_per_unit`, aiming half a radius ahead.
    ///
    /// # Errors
    /// A message saying what of `spec` is wrong.
    pub fn parse_path(spec: &str, metres_per_unit: f32, speed: f32) -> Result<Self, String> {
        let (kind, r) = spec.split_once(':').ok_or("expected `circle:R` or `eight:R`")?;
        let r_m: f32 = r
            .trim()
            .parse()
            .ok()
            .filter(|r: &f32| r.is_finite() && *r > 0.0)
            .ok_or_else(|| format!("the radius `{r}` is not a positive number of metres"))?;
        if !(metres_per_unit.is_finite() && metres_per_unit > 0.0) {
            return Err(format!("metres per unit {metres_per_unit} is not a positive number"));
        }
        let radius = r_m / metres_per_unit;
        let path = match kind.trim() {
            "circle" => SteerPath::circle(Vec2::ZERO, radius, 96),
            "eight" => SteerPath::figure_eight(Vec2::ZERO, radius, 96),
            other => return Err(format!("`{other}` is not a path (circle, eight)")),
        }?;
        Ok(Self::follow(path, 0.5 * radius, speed))
    }

    /// The goal at `t_s` seconds for a body at `position` (world x, z, file units) facing
    /// `facing` (radians, [`Steer::heading`]'s convention); `None` when it has not changed
    /// since the last call (a script between its entries), so the character's own choices
    /// (a behaviour request) hold until the next entry.
    pub fn goal(&mut self, t_s: f32, position: Vec2, facing: f32) -> Option<Steer> {
        let facing0 = *self.facing0.get_or_insert(facing);
        let speed = self.speed;
        match &mut self.source {
            Source::Path { path, lookahead, follower } => {
                let follower = follower.get_or_insert_with(|| {
                    PathFollower::new(path.placed(position, facing0), *lookahead, speed)
                });
                Some(follower.goal(position).0)
            }
            Source::Entries { entries, next, heading_deg } => {
                let mut changed = *next == 0;
                while *next < entries.len() && entries[*next].at_s() <= t_s + 1e-6 {
                    match &entries[*next] {
                        SteerEntry::Heading { degrees, .. } => *heading_deg = *degrees,
                        SteerEntry::Speed { speed: SteerSpeed::Value(v), .. } => {
                            self.speed = *v / self.metres_per_unit;
                        }
                        SteerEntry::Speed { speed: SteerSpeed::Gait(name), .. } => {
                            self.speed = self.gaits.iter().find(|g| &g.0 == name).map_or(self.speed, |g| g.1);
                        }
                    }
                    *next += 1;
                    changed = true;
                }
                changed.then(|| Steer::heading(facing0 + heading_deg.to_radians(), self.speed))
            }
        }
    }

    /// The path being followed, placed where the body started (`None` for a script, or
    /// before the first [`goal`](Self::goal)).
    #[must_use]
    pub fn placed_path(&self) -> Option<&SteerPath> {
        match &self.source {
            Source::Path { follower: Some(f), .. } => Some(f.path()),
            _ => None,
        }
    }

    /// The goal's speed now, file units per second.
    #[must_use]
    pub fn speed(&self) -> f32 {
        self.speed
    }
}

/// `gaits` with their behaviours' names.
fn named(gaits: &Gaits, behaviours: &[String]) -> Vec<(String, f32)> {
    gaits.all().iter().filter_map(|&(b, s)| Some((behaviours.get(b)?.clone(), s))).collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::runtime::steer::parse_steer_script;

    fn gaits() -> (Gaits, Vec<String>) {
        (Gaits::from_speeds([(0, 10.0), (1, 30.0)]), vec!["walk".to_owned(), "run".to_owned()])
    }

    #[test]
    fn a_script_turns_from_the_first_facing_and_changes_only_at_its_entries() {
        let (g, names) = gaits();
        let entries = parse_steer_script("0@0,90@2,speed=run@3,speed=2@4").unwrap();
        let mut s = SteerScript::from_entries(entries, &g, &names, 10.0, 0.05).unwrap();
        let facing = 0.5;
        let first = s.goal(0.0, Vec2::ZERO, facing).expect("the first call sets a goal");
        assert!((first.yaw().unwrap() - facing).abs() < 1e-5);
        assert!((first.speed() - 10.0).abs() < 1e-5);
        // Between entries nothing changes; the facing of later calls does not move the heading.
        assert_eq!(s.goal(1.0, Vec2::ONE, 2.0), None);
        let turned = s.goal(2.0, Vec2::ONE, 2.0).expect("the 90° entry");
        let want = crate::runtime::steer::wrap(facing + std::f32::consts::FRAC_PI_2);
        assert!((turned.yaw().unwrap() - want).abs() < 1e-5, "{turned:?}");
        assert!((s.goal(3.0, Vec2::ONE, 2.0).unwrap().speed() - 30.0).abs() < 1e-4, "the run's speed");
        // A number is metres per second: 2 m/s at 0.05 m per unit is 40 units/s.
        assert!((s.goal(4.5, Vec2::ONE, 2.0).unwrap().speed() - 40.0).abs() < 1e-3);
        assert_eq!(s.goal(9.0, Vec2::ONE, 2.0), None);
    }

    #[test]
    fn an_unknown_gait_is_named_with_the_known_ones() {
        let (g, names) = gaits();
        let entries = parse_steer_script("0@0,speed=fly@1").unwrap();
        let e = SteerScript::from_entries(entries, &g, &names, 10.0, 0.05).unwrap_err();
        assert!(e.contains("entry 1") && e.contains("`fly`") && e.contains("walk, run"), "{e}");
        let entries = parse_steer_script("0@0").unwrap();
        assert!(SteerScript::from_entries(entries, &g, &names, 10.0, 0.0).is_err());
    }

    #[test]
    fn path_specs_are_read_in_metres_and_bad_ones_named() {
        let s = SteerScript::parse_path("circle:4", 0.05, 20.0).unwrap();
        let Source::Path { path, lookahead, .. } = &s.source else { panic!("a path") };
        // 4 m at 0.05 m per unit: an 80-unit radius, about 2π·80 around.
        assert!((path.length() - std::f32::consts::TAU * 80.0).abs() < 2.0, "{}", path.length());
        assert!((lookahead - 40.0).abs() < 1e-4);
        assert!(SteerScript::parse_path("eight:2", 0.05, 20.0).is_ok());
        for (bad, says) in
            [("circle", "expected"), ("circle:-1", "radius"), ("square:3", "`square`"), ("eight:x", "`x`")]
        {
            let e = SteerScript::parse_path(bad, 0.05, 20.0).unwrap_err();
            assert!(e.contains(says), "{bad}: {e}");
        }
    }

    #[test]
    fn a_path_is_laid_at_the_body_and_pointed_along() {
        let path = SteerPath::circle(Vec2::ZERO, 40.0, 64).unwrap();
        let mut s = SteerScript::follow(path, 20.0, 15.0);
        assert!(s.placed_path().is_none());
        let at = Vec2::new(100.0, -50.0);
        let goal = s.goal(0.0, at, 0.0).unwrap();
        assert!((goal.speed() - 15.0).abs() < 1e-4);
        // Facing +Z, the goal points ahead (not back), and the path passes through the body.
        assert!(goal.velocity.y > 0.0, "{goal:?}");
        let placed = s.placed_path().expect("placed at the first goal");
        assert!(placed.nearest_within(at, (0.0, placed.length())).1 < 1.0);
        assert!(s.goal(1.0, at + Vec2::new(0.0, 5.0), 0.0).is_some(), "a path steers every call");
    }
}
