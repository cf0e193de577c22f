//! The per-frame systems: requests in, ticks, joint transforms out, events out.

use bevy::ecs::message::{MessageReader, MessageWriter};
use bevy::ecs::prelude::*;
use bevy::log::warn;
use bevy::time::Time;
use bevy::transform::components::Transform;
use bevy::utils::Parallel;
use bpmg_core::search::Scratch;

use crate::character::{BindStatus, BpmgCharacter, BpmgJoint};
use crate::{BpmgEvent, BpmgRequest, BpmgRequestFailed, RequestFailure};

/// Plans the requests of this frame with the plugin's scratch.
pub(crate) fn apply_requests(
    mut requests: MessageReader<BpmgRequest>,
    mut characters: Query<&mut BpmgCharacter>,
    mut failed: MessageWriter<BpmgRequestFailed>,
    mut scratch: Local<Option<Box<Scratch>>>,
) {
    for request in requests.read() {
        let failure = match characters.get_mut(request.entity) {
            Err(_) => RequestFailure::NoCharacter,
            // Lent for the search and taken back (the first search makes it).
            Ok(mut c) => {
                match c.character_mut().with_scratch(&mut scratch, |c| c.request(&request.behaviour)) {
                    Ok(_) => continue,
                    Err(e) => RequestFailure::Rejected(e),
                }
            }
        };
        warn!("bpmg: request `{}` for entity {}: {failure}", request.behaviour, request.entity);
        failed.write(BpmgRequestFailed {
            entity: request.entity,
            behaviour: request.behaviour.clone(),
            failure,
        });
    }
}

/// Ticks every bound character by the frame's time, in parallel, each task lending one
/// scratch of the plugin's (one per thread, kept between frames); a retargeted character's
/// retargeter follows its tick.
pub(crate) fn tick_characters(
    time: Res<Time>,
    mut characters: Query<&mut BpmgCharacter>,
    scratch: Local<Parallel<Option<Box<Scratch>>>>,
) {
    let dt_s = time.delta_secs();
    characters.par_iter_mut().for_each_init(
        || scratch.borrow_local_mut(),
        |scratch, mut c| {
            if c.status == BindStatus::Bound {
                // Retargeted characters also pose their scene's skeleton (no allocation).
                c.tick(dt_s, scratch);
            }
        },
    );
}

/// Writes every bound joint's local `Transform` from its character's pose, in parallel over
/// the joints.
pub(crate) fn write_joints(
    characters: Query<&BpmgCharacter>,
    mut joints: Query<(Entity, &BpmgJoint, &mut Transform)>,
) {
    joints.par_iter_mut().for_each(|(entity, joint, mut transform)| {
        // A joint whose character was removed, or re-bound to other entities, is left alone.
        if let Ok(c) = characters.get(joint.character)
            && c.joints().get(joint.joint as usize) == Some(&entity)
            && let Some(t) = c.joint_transform(joint.joint as usize)
        {
            *transform = t;
        }
    });
}

/// Sends the events of every character's last tick.
pub(crate) fn send_events(characters: Query<(Entity, &BpmgCharacter)>, mut events: MessageWriter<BpmgEvent>) {
    for (entity, c) in &characters {
        if c.status == BindStatus::Bound {
            events.write_batch(c.character().events().iter().map(|&event| BpmgEvent { entity, event }));
        }
    }
}
