//! A rig: the ordered, uniquely named cameras of one recording set-up.

use crate::camera::Camera;
use std::cmp::Ordering;
use thiserror::Error;

/// Two cameras given to [`Rig::new`] share a name (the name).
#[derive(Debug, Error, Clone, PartialEq, Eq)]
#[error("duplicate camera name {0:?}")]
pub struct DuplicateCamera(pub String);

/// A camera name the rig does not have (the name), from [`Rig::subset`].
#[derive(Debug, Error, Clone, PartialEq, Eq)]
#[error("no camera named {0:?}")]
pub struct UnknownCamera(pub String);

/// Cameras in natural name order (`cam_2` before `cam_10`), names unique.
#[derive(Clone, Debug, PartialEq)]
pub struct Rig {
    cameras: Vec<Camera>,
}

impl Rig {
    /// Builds a rig, sorting cameras naturally by name; an error naming a duplicate name.
    pub fn new(mut cameras: Vec<Camera>) -> Result<Rig, DuplicateCamera> {
        cameras.sort_by(|a, b| natural_cmp(&a.name, &b.name));
        if let Some(pair) = cameras.windows(2).find(|w| w[0].name == w[1].name) {
            return Err(DuplicateCamera(pair[0].name.clone()));
        }
        Ok(Rig { cameras })
    }

    /// The cameras in order.
    pub fn cameras(&self) -> &[Camera] {
        &self.cameras
    }

    /// Number of cameras.
    pub fn len(&self) -> usize {
        self.cameras.len()
    }

    /// True when the rig has no camera.
    pub fn is_empty(&self) -> bool {
        self.cameras.is_empty()
    }

    /// Camera names in order.
    pub fn names(&self) -> Vec<&str> {
        self.cameras.iter().map(|c| c.name.as_str()).collect()
    }

    /// Index of the camera with this name.
    pub fn index_of(&self, name: &str) -> Option<usize> {
        self.cameras.iter().position(|c| c.name == name)
    }

    /// The camera with this name.
    pub fn get(&self, name: &str) -> Option<&Camera> {
        self.index_of(name).map(|i| &self.cameras[i])
    }

    /// The rig restricted to the named cameras (kept in rig order); an error naming the
    /// first unknown one.
    pub fn subset(&self, names: &[&str]) -> Result<Rig, UnknownCamera> {
        if let Some(missing) = names.iter().find(|n| self.index_of(n).is_none()) {
            return Err(UnknownCamera(missing.to_string()));
        }
        // A part of a sorted rig with unique names is sorted with unique names.
        let cameras = self
            .cameras
            .iter()
            .filter(|c| names.contains(&c.name.as_str()))
            .cloned()
            .collect();
        Ok(Rig { cameras })
    }

    /// The rig with world units multiplied by `factor` (e.g. 1000 for metres -> millimetres).
    pub fn scaled(&self, factor: f64) -> Rig {
        Rig {
            cameras: self.cameras.iter().map(|c| c.scaled(factor)).collect(),
        }
    }

    /// Every camera resized to the same image size (see [`Camera::resized`]).
    pub fn resized(&self, width: u32, height: u32) -> Rig {
        Rig {
            cameras: self
                .cameras
                .iter()
                .map(|c| c.resized(width, height))
                .collect(),
        }
    }
}

/// Natural order of names: digit runs compare by value, everything else by character.
pub fn natural_cmp(a: &str, b: &str) -> Ordering {
    let (mut a, mut b) = (a, b);
    loop {
        match (a.chars().next(), b.chars().next()) {
            (None, None) => return Ordering::Equal,
            (None, Some(_)) => return Ordering::Less,
            (Some(_), None) => return Ordering::Greater,
            (Some(x), Some(y)) if x.is_ascii_digit() && y.is_ascii_digit() => {
                let (da, ra) = split_digits(a);
                let (db, rb) = split_digits(b);
                let (ta, tb) = (da.trim_start_matches('0'), db.trim_start_matches('0'));
                let order = ta
                    .len()
                    .cmp(&tb.len())
                    .then(ta.cmp(tb))
                    .then(da.len().cmp(&db.len()));
                if order != Ordering::Equal {
                    return order;
                }
                (a, b) = (ra, rb);
            }
            (Some(x), Some(y)) => {
                if x != y {
                    return x.cmp(&y);
                }
                (a, b) = (&a[x.len_utf8()..], &b[y.len_utf8()..]);
            }
        }
    }
}

fn split_digits(s: &str) -> (&str, &str) {
    let end = s.find(|c: char| !c.is_ascii_digit()).unwrap_or(s.len());
    s.split_at(end)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::camera::intrinsics;
    use nalgebra::{Point3, Vector3};

    fn camera(name: &str) -> Camera {
        Camera::look_at(
            name,
            [64, 48],
            intrinsics(50.0, 50.0, 32.0, 24.0),
            Point3::new(0.0, -5.0, 2.0),
            Point3::origin(),
            Vector3::z(),
        )
    }

    #[test]
    fn natural_order_sorts_numbers_by_value() {
        let mut names = vec!["cam_10", "cam_2", "cam_1", "Camera", "cam_02"];
        names.sort_by(|a, b| natural_cmp(a, b));
        assert_eq!(names, vec!["Camera", "cam_1", "cam_2", "cam_02", "cam_10"]);
    }

    #[test]
    fn rig_sorts_looks_up_and_rejects_duplicates() {
        let rig = Rig::new(vec![camera("cam_10"), camera("cam_2")]).unwrap();
        assert_eq!(rig.names(), vec!["cam_2", "cam_10"]);
        assert_eq!(rig.index_of("cam_10"), Some(1));
        assert!(rig.get("cam_3").is_none());
        let duplicate = Rig::new(vec![camera("a"), camera("a")]);
        assert_eq!(duplicate, Err(DuplicateCamera("a".to_string())));
        assert_eq!(
            duplicate.unwrap_err().to_string(),
            "duplicate camera name \"a\""
        );
        assert_eq!(rig.subset(&["cam_10"]).unwrap().names(), vec!["cam_10"]);
        assert_eq!(rig.subset(&["x"]), Err(UnknownCamera("x".to_string())));
        let millimetres = rig.scaled(1000.0);
        let (a, b) = (rig.cameras()[0].centre(), millimetres.cameras()[0].centre());
        assert!((b.coords - a.coords * 1000.0).norm() < 1e-9);
    }
}
