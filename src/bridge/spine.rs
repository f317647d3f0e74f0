//! What the cable-stayed and suspension generators share: the deck stations (key points
//! subdivided, the left half mirrored so that the mesh is symmetric about the centre), the deck
//! as a spine beam through them, and the checks of positive keys. Positions in m along X.

use anyhow::{anyhow, bail, Result};

use super::elements::BeamSection;
use super::model::{Element, FeModel};

/// Tolerance (m) under which two key positions or a station and a position are the same point.
const SAME_POINT: f64 = 1e-6;

/// `bridge.<family>.<key>` must be a positive finite number.
pub(super) fn positive(family: &str, key: &str, v: f64) -> Result<()> {
    if !(v > 0.0 && v.is_finite()) {
        bail!("bridge.{family}.{key} must be positive, got {v}");
    }
    Ok(())
}

/// The key positions sorted, points closer than 1 µm merged.
pub(super) fn sorted_keys(mut keys: Vec<f64>) -> Vec<f64> {
    keys.sort_by(|a, b| a.partial_cmp(b).unwrap());
    keys.dedup_by(|a, b| (*a - *b).abs() < SAME_POINT);
    keys
}

/// The sorted key positions with each interval split into equal elements of at most `h`.
pub(super) fn subdivide(keys: &[f64], h: f64) -> Vec<f64> {
    let mut xs = vec![keys[0]];
    for w in keys.windows(2) {
        let ne = ((w[1] - w[0]) / h - 1e-9).ceil().max(1.0) as usize;
        for e in 1..=ne {
            xs.push(w[0] + (w[1] - w[0]) * e as f64 / ne as f64);
        }
    }
    xs
}

/// The stations of a structure of length `total` symmetric about its centre: `left` (ending at
/// the centre) followed by the mirror images total − x of its points before the centre.
pub(super) fn mirrored(left: &[f64], total: f64) -> Vec<f64> {
    let mut all = left.to_vec();
    all.extend(left[..left.len() - 1].iter().rev().map(|x| total - x));
    all
}

/// An FE model (consistent masses) whose deck is a spine beam of `section` through the
/// stations `xs` on the X axis: node i at station i, element i between nodes i − 1 and i.
pub(super) fn spine_model(xs: &[f64], section: BeamSection) -> FeModel {
    let mut model = FeModel {
        consistent_mass: true,
        ..Default::default()
    };
    model.nodes.extend(xs.iter().map(|&x| [x, 0.0, 0.0]));
    model.deck = (0..xs.len()).collect();
    model.elements.extend((1..xs.len()).map(|i| Element::Beam {
        nodes: [i - 1, i],
        section,
        orientation: None,
    }));
    model
}

/// The index of the station at X (within 1 µm) of the sorted stations `xs`; an internal error
/// when the mesh has none (every generator puts a station at each point it connects).
pub(super) fn station(xs: &[f64], x: f64) -> Result<usize> {
    let k = xs.partition_point(|&s| s < x - SAME_POINT);
    if k < xs.len() && (xs[k] - x).abs() < SAME_POINT {
        Ok(k)
    } else {
        Err(anyhow!("internal: no deck node at X = {x}"))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn stations_are_subdivided_mirrored_and_found() {
        let keys = sorted_keys(vec![50.0, 0.0, 30.0, 30.0 + 1e-7]);
        assert_eq!(keys, [0.0, 30.0, 50.0]);
        let left = subdivide(&keys, 12.0);
        assert_eq!(left, [0.0, 10.0, 20.0, 30.0, 40.0, 50.0]);
        let all = mirrored(&left, 100.0);
        assert_eq!(all.len(), 11);
        assert_eq!(all[6..], [60.0, 70.0, 80.0, 90.0, 100.0]);
        assert_eq!(station(&all, 70.0 + 1e-8).unwrap(), 7);
        assert!(station(&all, 75.0).is_err());
        assert!(positive("suspension", "sag", 0.0)
            .unwrap_err()
            .to_string()
            .contains("bridge.suspension.sag"));
    }
}
