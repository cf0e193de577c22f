//! The [`Player`](super::Player) of a `bpmg_core::runtime::MatchingCharacter`: motion matching, one whole-body
//! cursor that jumps wherever the search says, blended by inertialization.

use bpmg_core::pose::Pose;
use bpmg_core::runtime::{BlendMode, Gaits, MatchingCharacter, Steer};

use super::{Method, PartActivity, PartView, RequestOutcome};

/// A motion-matching character and the frames since its last request.
#[derive(Clone, Debug)]
pub struct MatchingDriver {
    character: MatchingCharacter,
}

impl MatchingDriver {
    /// Wraps `character`.
    #[must_use]
    pub fn new(character: MatchingCharacter) -> Self {
        Self { character }
    }
}

impl MatchingDriver {
    /// [`Player::method`](super::Player::method).
    pub fn method(&self) -> Method {
        Method::Mm
    }

    /// [`Player::request`](super::Player::request).
    pub fn request(&mut self, behaviour: usize) -> RequestOutcome {
        let Some(name) = self.character.database().behaviours().get(behaviour).cloned() else {
            return RequestOutcome::refused(behaviour, format!("no behaviour #{behaviour}"));
        };
        match self.character.request(&name) {
            // The search runs at once: a jump now is a response of 0 frames. How long the
            // transition takes is only known as it plays (motion matching plans nothing).
            Ok(s) => RequestOutcome {
                behaviour,
                response_frames: self.character.response().map(|r| r.round() as u32),
                transition_frames: None,
                refused: (!s.jumped && self.character.response().is_none())
                    .then(|| "no frame of the behaviour is nearer than the one playing".to_owned()),
            },
            Err(e) => RequestOutcome::refused(behaviour, e.to_string()),
        }
    }

    /// [`Player::set_steer`](super::Player::set_steer).
    pub fn set_steer(&mut self, goal: Option<Steer>) {
        self.character.set_steer(goal);
    }

    /// [`Player::steer`](super::Player::steer).
    pub fn steer(&self) -> Option<Steer> {
        self.character.steer()
    }

    /// [`Player::facing`](super::Player::facing).
    pub fn facing(&self) -> f32 {
        self.character.facing()
    }

    /// [`Player::gaits`](super::Player::gaits).
    pub fn gaits(&self) -> &Gaits {
        self.character.gaits()
    }

    /// [`Player::tick`](super::Player::tick).
    pub fn tick(&mut self, dt_s: f32) {
        self.character.tick(dt_s);
    }

    /// [`Player::pose`](super::Player::pose).
    pub fn pose(&self) -> &Pose {
        self.character.pose()
    }

    /// [`Player::behaviour`](super::Player::behaviour).
    pub fn behaviour(&self) -> usize {
        self.character.behaviour_index()
    }

    /// [`Player::parts`](super::Player::parts).
    pub fn parts(&self) -> Vec<PartView> {
        let db = self.character.database();
        let clip = self.character.clip();
        let activity = if self.character.blending() {
            PartActivity::Transition { frames_left: 0, blending: true }
        } else {
            PartActivity::Playing
        };
        vec![PartView {
            name: bpmg_core::parts::WHOLE_BODY.to_owned(),
            behaviour: self.character.playing_behaviour(),
            clip: self.character.motion().clips().get(clip).map_or_else(String::new, |c| c.name.clone()),
            frame: self.character.frame(),
            clip_frames: db.clip_frames(clip),
            activity,
            timeline: None,
        }]
    }

    /// Motion matching always inertializes its jumps (the crossfade is the graphs' paper
    /// runtime): nothing to switch.
    pub fn set_blend(&mut self, _blend: BlendMode) {}

    /// [`Player::set_foot_lock`](super::Player::set_foot_lock).
    pub fn set_foot_lock(&mut self, on: bool) {
        // A skeleton without legs has nothing to switch.
        let _ = self.character.set_foot_lock(on);
    }
}
