//! `--preset auto`: the room cube or subject-centred volumes, chosen from how large the
//! localiser's cube around the subject is against the room cube. Both volumes have the same
//! number of voxels, so the smaller one sees the subject finer: subject-centred volumes are
//! chosen when they are at least 1.25 times finer than the room cube. On the synthetic
//! benchmark the subject's cube is 1.28 times the room cube's side in the 500 mm arena (room
//! chosen) and 0.65 times it in the 1000 mm arena (subject chosen); the README's preset table
//! gives the validation figures behind each choice.

/// The preset name that asks for the choice.
pub const AUTO: &str = "auto";
/// The choice for a subject that is large in the room cube.
pub const ROOM: &str = "cpu-room";
/// The choice for a subject that is small in the room cube.
pub const SUBJECT: &str = "cpu-subject";
/// Subject-centred volumes when the subject's cube side is at most this share of the room
/// cube's side.
pub const SUBJECT_SHARE: f64 = 0.8;

/// What `--preset auto` chose and why.
#[derive(Clone, Debug, PartialEq)]
pub struct AutoChoice {
    /// The embedded preset chosen ([`ROOM`] or [`SUBJECT`]).
    pub preset: &'static str,
    /// One line saying which and why, with the sizes compared.
    pub reason: String,
}

/// The choice for a room cube of side `room_side` and a subject cube of side `subject_side`
/// (the localiser tracks' suggestion or the user's `--subject-side`; `None` without either),
/// both in `unit` (a name such as `mm`, or `units` when the scene states none).
pub fn choose(room_side: f64, subject_side: Option<f64>, unit: &str) -> AutoChoice {
    let Some(subject) = subject_side.filter(|s| s.is_finite() && *s > 0.0) else {
        return AutoChoice {
            preset: ROOM,
            reason: format!(
                "--preset auto: {ROOM}, as the subject's size is not known (no localiser \
                 tracks and no --subject-side)"
            ),
        };
    };
    let share = subject / room_side;
    let sizes = format!(
        "the subject's cube ({subject:.0} {unit}) is {share:.2} of the room cube's side \
         ({room_side:.0} {unit})"
    );
    if share <= SUBJECT_SHARE {
        AutoChoice {
            preset: SUBJECT,
            reason: format!(
                "--preset auto: {SUBJECT}, as {sizes}, at most {SUBJECT_SHARE}: volumes that \
                 follow the subject see it {:.2} times finer",
                1.0 / share
            ),
        }
    } else {
        AutoChoice {
            preset: ROOM,
            reason: format!(
                "--preset auto: {ROOM}, as {sizes}, over {SUBJECT_SHARE}: volumes that follow \
                 the subject would see it little finer, or coarser"
            ),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_benchmark_arenas_get_the_room_and_the_subject_cube() {
        // The localiser's median suggested sides on the synthetic benchmark's two arenas.
        let small_arena = choose(500.0, Some(640.0), "mm");
        assert_eq!(small_arena.preset, ROOM);
        assert!(
            small_arena
                .reason
                .contains("1.28 of the room cube's side (500 mm)"),
            "{}",
            small_arena.reason
        );
        let large_arena = choose(1000.0, Some(650.0), "mm");
        assert_eq!(large_arena.preset, SUBJECT);
        assert!(
            large_arena.reason.contains("0.65") && large_arena.reason.contains("1.54 times"),
            "{}",
            large_arena.reason
        );
    }

    #[test]
    fn the_limit_itself_chooses_the_subject_and_just_over_it_the_room() {
        assert_eq!(choose(1000.0, Some(800.0), "mm").preset, SUBJECT);
        assert_eq!(choose(1000.0, Some(800.5), "mm").preset, ROOM);
    }

    #[test]
    fn an_unknown_or_meaningless_subject_size_keeps_the_room_cube() {
        for side in [
            None,
            Some(0.0),
            Some(-3.0),
            Some(f64::NAN),
            Some(f64::INFINITY),
        ] {
            let choice = choose(1000.0, side, "units");
            assert_eq!(choice.preset, ROOM, "{side:?}");
            assert!(choice.reason.contains("not known"), "{}", choice.reason);
        }
    }

    #[test]
    fn both_choices_are_embedded_presets_that_differ_in_the_cube_and_the_forms_of_our_losses() {
        let room = crate::Preset::resolve(ROOM, None, &[]).unwrap();
        let subject = crate::Preset::resolve(SUBJECT, None, &[]).unwrap();
        assert_eq!(room.model.cube, crate::model::CubeMode::Room);
        assert_eq!(subject.model.cube, crate::model::CubeMode::Subject);
        // The subject cube keeps the first forms it was measured with.
        assert_eq!(subject.loss.forward_share, 1.0);
        assert_eq!(subject.loss.silhouette_region, crate::SilhouetteRegion::All);
        let mut same = subject.clone();
        same.model.cube = room.model.cube;
        same.name = room.name.clone();
        same.loss.forward_share = room.loss.forward_share;
        same.loss.silhouette_region = room.loss.silhouette_region;
        assert_eq!(same.to_toml().unwrap(), room.to_toml().unwrap());
    }
}
