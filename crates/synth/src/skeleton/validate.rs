//! Validation of skeleton files: value ranges, and the parent links (one root, no unknown
//! parent, no duplicate, no cycle) resolved into a parents-first order.

use super::{JointSpec, Part, SkeletonFile};

pub(super) fn validate_values(file: &SkeletonFile) -> Result<(), String> {
    if file.joints.len() < 2 {
        return Err("needs at least 2 joints".into());
    }
    let s = &file.scene;
    let positive = [
        ("scene.arena", s.arena),
        ("scene.wall_height", s.wall_height),
        ("scene.agent_height", s.agent_height),
        ("scene.fps", s.fps),
        ("scene.camera_distance", s.camera_distance),
        ("scene.camera_height", s.camera_height),
        ("scene.floor_tile", s.floor_tile),
        ("motion.walk_speed", file.motion.walk_speed),
        ("motion.stride", file.motion.stride),
        ("motion.turn_rate", file.motion.turn_rate),
    ];
    if let Some((name, _)) = positive.iter().find(|(_, v)| !(v.is_finite() && *v > 0.0)) {
        return Err(format!("{name} must be a positive number"));
    }
    if !(s.roam > 0.0 && s.roam <= 1.0) {
        return Err("scene.roam must be in (0, 1]".into());
    }
    let m = &file.motion;
    let weights = [m.walk, m.pause, m.rear, m.explore];
    if weights.iter().any(|w| !(w.is_finite() && *w >= 0.0)) || m.walk <= 0.0 {
        return Err("motion weights must be >= 0 and motion.walk > 0".into());
    }
    if m.waypoint_grid == 0 {
        return Err("motion.waypoint_grid must be >= 1".into());
    }
    let v = &file.variation;
    if !(0.0..0.5).contains(&v.proportion) || !(0.0..1.0).contains(&v.colour) {
        return Err(
            "variation.proportion must be in [0, 0.5) and variation.colour in [0, 1)".into(),
        );
    }
    for joint in &file.joints {
        let name = &joint.name;
        if joint.offset.iter().any(|v| !v.is_finite()) {
            return Err(format!("joint {name}: offset must be finite"));
        }
        for (axis, [lo, hi]) in joint.limits.iter().enumerate() {
            if !(lo.is_finite() && hi.is_finite() && *lo <= 0.0 && 0.0 <= *hi && lo < hi) {
                return Err(format!(
                    "joint {name}: limits of axis {axis} must satisfy min <= 0 <= max, min < max (rest pose inside)"
                ));
            }
        }
        let sizes_ok = match &joint.part {
            Part::None => true,
            Part::Capsule { radius } | Part::Sphere { radius } => *radius > 0.0,
            Part::Ellipsoid { radii } => radii.iter().all(|r| *r > 0.0),
        };
        if !sizes_ok {
            return Err(format!("joint {name}: body part sizes must be positive"));
        }
        if joint.parent.is_none()
            && matches!(joint.part, Part::Capsule { .. } | Part::Ellipsoid { .. })
        {
            return Err(format!(
                "joint {name}: the root has no bone; use a sphere or none"
            ));
        }
    }
    Ok(())
}

/// Orders joints parents-first (stable) and resolves parent names; detects unknown parents,
/// duplicate names, several roots and cycles.
pub(super) fn order_parents_first(
    joints: &[JointSpec],
) -> Result<(Vec<JointSpec>, Vec<Option<usize>>), String> {
    let index_of = |name: &str| joints.iter().position(|j| j.name == name);
    let mut parent_of = Vec::with_capacity(joints.len());
    for (i, joint) in joints.iter().enumerate() {
        if index_of(&joint.name) != Some(i) {
            return Err(format!("joint name {} appears twice", joint.name));
        }
        parent_of.push(match &joint.parent {
            None => None,
            Some(p) => Some(
                index_of(p).ok_or_else(|| format!("joint {}: unknown parent {p}", joint.name))?,
            ),
        });
    }
    let roots: Vec<&str> = (0..joints.len())
        .filter(|&i| parent_of[i].is_none())
        .map(|i| joints[i].name.as_str())
        .collect();
    if roots.len() != 1 {
        return Err(format!(
            "needs exactly one root joint (without parent), found {roots:?}"
        ));
    }
    let mut placed: Vec<Option<usize>> = vec![None; joints.len()];
    let mut order = Vec::with_capacity(joints.len());
    while order.len() < joints.len() {
        let before = order.len();
        for i in 0..joints.len() {
            let ready = placed[i].is_none() && parent_of[i].is_none_or(|p| placed[p].is_some());
            if ready {
                placed[i] = Some(order.len());
                order.push(i);
            }
        }
        if order.len() == before {
            let stuck: Vec<&str> = (0..joints.len())
                .filter(|&i| placed[i].is_none())
                .map(|i| joints[i].name.as_str())
                .collect();
            return Err(format!("parent links form a cycle through {stuck:?}"));
        }
    }
    let ordered = order.iter().map(|&i| joints[i].clone()).collect();
    let parents = order
        .iter()
        .map(|&i| parent_of[i].and_then(|p| placed[p]))
        .collect();
    Ok((ordered, parents))
}
