//! Steering by hand: held keys (WASD, the arrows, Shift, Ctrl) or a gamepad's left stick become
//! a [`SteerInput`] (a direction on the screen and a pace), and [`SteerControl`] turns the
//! inputs of successive frames into steering goals for the characters, relative to the camera.
//!
//! A goal is sent only when what the player asks for changes (a key pressed or let go, the stick
//! moved, the camera turned far enough that "away from the camera" points elsewhere), so a
//! behaviour request by number key holds until the player steers again. Letting go of every
//! key sends one last goal: straight on at the slowest gait.

use bpmg_core::runtime::Steer;
use glam::Vec2;

/// Stick tilts below this are the stick at rest.
pub const STICK_DEAD_ZONE: f32 = 0.2;
/// A held direction is sent again when the camera has turned it by more than this (radians).
const RESEND_ANGLE: f32 = 0.05;
/// A stick's tilt is sent again when it changed by more than this.
const RESEND_TILT: f32 = 0.05;

/// How fast the player asks to go.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Pace {
    /// The slowest gait (Ctrl, or no key held).
    Slowest,
    /// The middle gait (a direction key alone).
    Cruise,
    /// The fastest gait (Shift).
    Fastest,
    /// A stick's tilt, 0 to 1, from the slowest gait's speed to the fastest's.
    Tilt(f32),
}

/// The steering keys held in one frame.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct SteerKeys {
    /// W or the up arrow: away from the camera.
    pub forward: bool,
    /// S or the down arrow: toward the camera.
    pub back: bool,
    /// A or the left arrow.
    pub left: bool,
    /// D or the right arrow.
    pub right: bool,
    /// Shift: the fastest gait.
    pub fast: bool,
    /// Ctrl: the slowest gait.
    pub slow: bool,
}

impl SteerKeys {
    /// The keys held in `input`.
    #[must_use]
    pub fn from_input(input: &egui::InputState) -> Self {
        use egui::Key;
        let down = |a: Key, b: Key| input.key_down(a) || input.key_down(b);
        Self {
            forward: down(Key::W, Key::ArrowUp),
            back: down(Key::S, Key::ArrowDown),
            left: down(Key::A, Key::ArrowLeft),
            right: down(Key::D, Key::ArrowRight),
            fast: input.modifiers.shift,
            slow: input.modifiers.ctrl,
        }
    }

    /// What the keys ask for: `None` when no direction key is held (or opposite keys cancel).
    #[must_use]
    pub fn input(&self) -> Option<SteerInput> {
        let axis = |plus: bool, minus: bool| f32::from(u8::from(plus)) - f32::from(u8::from(minus));
        let dir = Vec2::new(axis(self.right, self.left), axis(self.forward, self.back));
        if dir == Vec2::ZERO {
            return None;
        }
        let pace = if self.fast {
            Pace::Fastest
        } else if self.slow {
            Pace::Slowest
        } else {
            Pace::Cruise
        };
        Some(SteerInput { direction: dir.normalize(), pace })
    }
}

/// A gamepad's left stick: `x` to the right, `y` forward (away from the camera), each −1 to 1.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Stick {
    /// Right.
    pub x: f32,
    /// Forward.
    pub y: f32,
}

impl Stick {
    /// What the stick asks for: its direction, its tilt as the pace; `None` inside the dead zone.
    #[must_use]
    pub fn input(&self) -> Option<SteerInput> {
        let v = Vec2::new(self.x, self.y);
        if !v.is_finite() {
            return None;
        }
        let tilt = v.length().min(1.0);
        if tilt < STICK_DEAD_ZONE {
            return None;
        }
        let pace = Pace::Tilt(((tilt - STICK_DEAD_ZONE) / (1.0 - STICK_DEAD_ZONE)).clamp(0.0, 1.0));
        Some(SteerInput { direction: v / v.length(), pace })
    }
}

/// What the player asks for in one frame: a direction on the screen (unit length; `x` right,
/// `y` away from the camera) and a pace.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SteerInput {
    /// Unit direction on the screen.
    pub direction: Vec2,
    /// How fast.
    pub pace: Pace,
}

/// The ground speeds (file units per second) a pace picks from: the gaits' speeds.
#[must_use]
pub fn pace_speed(pace: Pace, speeds: &[f32]) -> f32 {
    let (Some(&slowest), Some(&fastest)) = (speeds.first(), speeds.last()) else { return 0.0 };
    match pace {
        Pace::Slowest => slowest,
        Pace::Fastest => fastest,
        // The middle gait, or the slower of the two middle ones.
        Pace::Cruise => speeds[(speeds.len() - 1) / 2],
        Pace::Tilt(t) => slowest + t.clamp(0.0, 1.0) * (fastest - slowest),
    }
}

/// The world heading (radians from +Z toward +X, [`Steer::heading`]'s convention) of a screen
/// direction seen from a camera at `camera_yaw` ([`crate::render::scene::OrbitCamera::yaw`]):
/// `y` is away from the camera on the ground, `x` to the screen's right.
#[must_use]
pub fn world_heading(direction: Vec2, camera_yaw: f32) -> f32 {
    // The eye sits at yaw `camera_yaw` around the target, so "away" is the opposite heading.
    let away = Vec2::new(-camera_yaw.sin(), -camera_yaw.cos());
    let right = Vec2::new(-away.y, away.x);
    let w = away * direction.y + right * direction.x;
    w.x.atan2(w.y)
}

/// A goal to give every character, or the last one when the player let go.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum SteerCommand {
    /// Go toward world heading `yaw` (radians) at `speed` (file units per second).
    Go {
        /// World heading.
        yaw: f32,
        /// Ground speed, file units per second.
        speed: f32,
    },
    /// Every key was let go: each character goes straight on (its own facing) at this speed,
    /// the slowest gait's.
    Ease {
        /// Ground speed, file units per second.
        speed: f32,
    },
}

impl SteerCommand {
    /// The goal for a character facing `facing` (radians).
    #[must_use]
    pub fn goal(&self, facing: f32) -> Steer {
        match *self {
            SteerCommand::Go { yaw, speed } => Steer::heading(yaw, speed),
            SteerCommand::Ease { speed } => Steer::heading(facing, speed),
        }
    }
}

/// Turns each frame's [`SteerInput`] into goal changes (see the module).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct SteerControl {
    /// The last goal sent while a direction was held.
    held: Option<(f32, f32)>,
    /// Whether the player has steered since the start (before that, no key is no goal at all).
    steered: bool,
}

impl SteerControl {
    /// The command for this frame's input, `None` when nothing changed. `speeds` are the
    /// gaits' speeds, slowest first; `camera_yaw` the view's.
    pub fn update(
        &mut self,
        input: Option<SteerInput>,
        camera_yaw: f32,
        speeds: &[f32],
    ) -> Option<SteerCommand> {
        match input {
            Some(i) => {
                let yaw = world_heading(i.direction, camera_yaw);
                let speed = pace_speed(i.pace, speeds);
                let top = speeds.last().copied().unwrap_or(1.0).max(1e-6);
                let same = self.held.is_some_and(|(y, s)| {
                    bpmg_core::runtime::steer::wrap(y - yaw).abs() <= RESEND_ANGLE
                        && (s - speed).abs() <= RESEND_TILT * top
                });
                if same {
                    return None;
                }
                self.held = Some((yaw, speed));
                self.steered = true;
                Some(SteerCommand::Go { yaw, speed })
            }
            None => {
                if self.held.take().is_some() {
                    return Some(SteerCommand::Ease { speed: pace_speed(Pace::Slowest, speeds) });
                }
                None
            }
        }
    }

    /// Whether the player has steered (a goal was sent) since the start or the last reset.
    #[must_use]
    pub fn has_steered(&self) -> bool {
        self.steered
    }
}

/// The behaviour a character stands in when the player lets go of the keys, where the data has
/// one: the first named `stop`, `stand`, `standing` or `idle` (any case, or starting with
/// `idle`/`stand`, as `idle_breathe`); `None` leaves it on the slowest gait.
#[must_use]
pub fn rest_behaviour(behaviours: &[String]) -> Option<usize> {
    behaviours.iter().position(|b| {
        let b = b.to_ascii_lowercase();
        b == "stop" || b.starts_with("stand") || b.starts_with("idle")
    })
}

/// Half-life (seconds) of the heading in [`coming_path`]: the turn a goal asks for, as motion
/// matching's query trajectory simulates it.
pub const COMING_HALFLIFE_S: f32 = 0.3;

/// The ground path (file units, `samples` points over `seconds`, starting at `position`) a
/// body facing `facing` takes toward `goal` if its heading follows a critically damped spring
/// to the goal's (half-life [`COMING_HALFLIFE_S`]) at the goal's speed: what the goal asks for,
/// drawn ahead of each character.
#[must_use]
pub fn coming_path(position: Vec2, facing: f32, goal: Steer, seconds: f32, samples: usize) -> Vec<Vec2> {
    let Some(target) = goal.yaw() else { return vec![position] };
    let samples = samples.max(2);
    let e0 = bpmg_core::runtime::steer::wrap(facing - target);
    let k = 2.0 * std::f32::consts::LN_2 / COMING_HALFLIFE_S;
    let dt = seconds / (samples - 1) as f32;
    let mut p = position;
    let mut out = vec![p];
    for i in 1..samples {
        let t = (i as f32 - 0.5) * dt;
        let yaw = target + e0 * (1.0 + k * t) * (-k * t).exp();
        p += Vec2::new(yaw.sin(), yaw.cos()) * goal.speed() * dt;
        out.push(p);
    }
    out
}

#[cfg(test)]
mod tests {
    use std::f32::consts::{FRAC_PI_2, PI};

    use super::*;

    const SPEEDS: [f32; 4] = [10.0, 20.0, 25.0, 40.0];

    fn close(a: f32, b: f32) -> bool {
        bpmg_core::runtime::steer::wrap(a - b).abs() < 1e-4
    }

    #[test]
    fn keys_map_to_screen_directions_and_paces() {
        let k = SteerKeys { forward: true, ..SteerKeys::default() };
        assert_eq!(k.input(), Some(SteerInput { direction: Vec2::Y, pace: Pace::Cruise }));
        let k = SteerKeys { forward: true, right: true, fast: true, ..SteerKeys::default() };
        let i = k.input().unwrap();
        assert!((i.direction - Vec2::new(1.0, 1.0).normalize()).length() < 1e-6);
        assert_eq!(i.pace, Pace::Fastest);
        let k = SteerKeys { left: true, slow: true, ..SteerKeys::default() };
        assert_eq!(k.input().unwrap().pace, Pace::Slowest);
        // Opposite keys cancel; modifiers alone steer nowhere.
        assert_eq!(SteerKeys { left: true, right: true, ..SteerKeys::default() }.input(), None);
        assert_eq!(SteerKeys { fast: true, ..SteerKeys::default() }.input(), None);
    }

    #[test]
    fn paces_pick_the_gaits_speeds() {
        assert_eq!(pace_speed(Pace::Slowest, &SPEEDS), 10.0);
        assert_eq!(pace_speed(Pace::Cruise, &SPEEDS), 20.0);
        assert_eq!(pace_speed(Pace::Fastest, &SPEEDS), 40.0);
        assert_eq!(pace_speed(Pace::Tilt(0.5), &SPEEDS), 25.0);
        assert_eq!(pace_speed(Pace::Cruise, &[]), 0.0);
        assert_eq!(pace_speed(Pace::Cruise, &[7.0]), 7.0);
    }

    #[test]
    fn directions_are_relative_to_the_camera() {
        // Yaw 0: the eye sits on +Z looking toward −Z, the screen's right is +X.
        assert!(close(world_heading(Vec2::Y, 0.0), PI), "W goes away from the camera, to −Z");
        assert!(close(world_heading(Vec2::X, 0.0), FRAC_PI_2), "D goes to +X");
        assert!(close(world_heading(-Vec2::X, 0.0), -FRAC_PI_2), "A goes to −X");
        assert!(close(world_heading(-Vec2::Y, 0.0), 0.0), "S comes toward the camera, to +Z");
        // Orbiting the camera a quarter turn turns every key with it.
        for d in [Vec2::X, Vec2::Y, -Vec2::X, Vec2::new(0.6, 0.8)] {
            assert!(close(world_heading(d, FRAC_PI_2), world_heading(d, 0.0) + FRAC_PI_2), "{d}");
        }
    }

    #[test]
    fn the_stick_has_a_dead_zone_and_its_tilt_is_the_pace() {
        assert_eq!(Stick { x: 0.1, y: 0.1 }.input(), None);
        assert_eq!(Stick { x: f32::NAN, y: 0.9 }.input(), None);
        let i = Stick { x: 0.0, y: 1.0 }.input().unwrap();
        assert_eq!(i.pace, Pace::Tilt(1.0));
        assert_eq!(i.direction, Vec2::Y);
        let Pace::Tilt(t) = Stick { x: -0.6, y: 0.0 }.input().unwrap().pace else { panic!() };
        assert!((t - 0.5).abs() < 1e-6, "{t}");
        // Over-tilted diagonals are clamped to full speed.
        assert_eq!(Stick { x: 1.0, y: 1.0 }.input().unwrap().pace, Pace::Tilt(1.0));
    }

    #[test]
    fn letting_go_stands_where_the_data_can() {
        let names = |v: &[&str]| v.iter().map(|s| (*s).to_owned()).collect::<Vec<_>>();
        assert_eq!(rest_behaviour(&names(&["walk", "jog", "stop", "jump"])), Some(2));
        assert_eq!(rest_behaviour(&names(&["walk", "Idle_Breathe"])), Some(1));
        assert_eq!(rest_behaviour(&names(&["walk", "run", "slow_walk"])), None);
        assert_eq!(rest_behaviour(&names(&["walk", "stopwatch_check"])), None, "whole words only");
    }

    #[test]
    fn the_coming_path_turns_from_the_facing_into_the_goal() {
        // Facing +Z, asked to go +X at 10 units/s: the path starts ahead, ends heading +X.
        let goal = Steer::heading(FRAC_PI_2, 10.0);
        let p = coming_path(Vec2::ZERO, 0.0, goal, 1.0, 21);
        assert_eq!(p.len(), 21);
        assert!(p[1].y > p[1].x, "it starts along the facing: {:?}", p[1]);
        let last = p[20] - p[19];
        assert!(last.x > 0.0 && last.y.abs() < 0.1 * last.x, "it ends along the goal: {last}");
        let length: f32 = p.windows(2).map(|w| w[0].distance(w[1])).sum();
        assert!((length - 10.0).abs() < 0.05, "one second at the goal's speed: {length}");
        assert_eq!(coming_path(Vec2::ONE, 0.0, Steer::default(), 1.0, 5), vec![Vec2::ONE]);
    }

    #[test]
    fn goals_are_sent_on_change_only_and_letting_go_eases_to_the_slowest_gait() {
        let mut c = SteerControl::default();
        assert_eq!(c.update(None, 0.0, &SPEEDS), None, "no key before any steering: no goal");
        assert!(!c.has_steered());
        let w = SteerKeys { forward: true, ..SteerKeys::default() }.input();
        assert_eq!(c.update(w, 0.0, &SPEEDS), Some(SteerCommand::Go { yaw: PI, speed: 20.0 }));
        assert!(c.has_steered());
        // Held still: nothing new, so a behaviour request made meanwhile holds.
        assert_eq!(c.update(w, 0.0, &SPEEDS), None);
        assert_eq!(c.update(w, 0.01, &SPEEDS), None, "a tiny orbit resends nothing");
        // The camera turns: the same key now means another world direction.
        let Some(SteerCommand::Go { yaw, .. }) = c.update(w, 0.5, &SPEEDS) else { panic!("resent") };
        assert!(close(yaw, PI + 0.5));
        // Shift: the fastest gait.
        let fast = SteerKeys { forward: true, fast: true, ..SteerKeys::default() }.input();
        assert!(matches!(c.update(fast, 0.5, &SPEEDS), Some(SteerCommand::Go { speed: 40.0, .. })));
        // Let go: once, straight on at the slowest gait; then nothing.
        let ease = c.update(None, 0.5, &SPEEDS);
        assert_eq!(ease, Some(SteerCommand::Ease { speed: 10.0 }));
        assert_eq!(c.update(None, 0.5, &SPEEDS), None);
        let g = ease.unwrap().goal(1.25);
        assert!(close(g.yaw().unwrap(), 1.25) && (g.speed() - 10.0).abs() < 1e-5);
    }
}
