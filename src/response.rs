//! Response recorders: peaks of the static and dynamic responses and the impact coefficient.
//!
//! Peaks are taken in the sense of the static extreme: the static peak is the static response of
//! largest magnitude (with its sign), the dynamic peak the extreme of the dynamic response on the
//! same side (its maximum if the static peak is positive, its minimum otherwise), and
//! (1 + I) = dynamic peak / static peak.

pub mod comfort;

/// Running extremes of one response quantity, and the times (s) the dynamic extremes occurred.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Peaks {
    pub static_max: f64,
    pub static_min: f64,
    pub dynamic_max: f64,
    pub dynamic_min: f64,
    /// Times of `dynamic_max` and `dynamic_min` (s; NaN before the first record).
    pub t_dynamic_max: f64,
    pub t_dynamic_min: f64,
}

impl Default for Peaks {
    fn default() -> Self {
        Self {
            static_max: f64::NEG_INFINITY,
            static_min: f64::INFINITY,
            dynamic_max: f64::NEG_INFINITY,
            dynamic_min: f64::INFINITY,
            t_dynamic_max: f64::NAN,
            t_dynamic_min: f64::NAN,
        }
    }
}

impl Peaks {
    /// Records the static and dynamic values at time `t` (s).
    #[inline]
    pub fn record(&mut self, t: f64, static_value: f64, dynamic_value: f64) {
        self.static_max = self.static_max.max(static_value);
        self.static_min = self.static_min.min(static_value);
        if dynamic_value > self.dynamic_max {
            self.dynamic_max = dynamic_value;
            self.t_dynamic_max = t;
        }
        if dynamic_value < self.dynamic_min {
            self.dynamic_min = dynamic_value;
            self.t_dynamic_min = t;
        }
    }

    /// Time (s) of the dynamic peak.
    pub fn t_dynamic_peak(&self) -> f64 {
        if self.static_max.abs() >= self.static_min.abs() {
            self.t_dynamic_max
        } else {
            self.t_dynamic_min
        }
    }

    /// Static peak (signed).
    pub fn static_peak(&self) -> f64 {
        if self.static_max.abs() >= self.static_min.abs() {
            self.static_max
        } else {
            self.static_min
        }
    }

    /// Dynamic peak on the side of the static peak.
    pub fn dynamic_peak(&self) -> f64 {
        if self.static_max.abs() >= self.static_min.abs() {
            self.dynamic_max
        } else {
            self.dynamic_min
        }
    }

    /// (1 + I); NaN when the static peak is zero.
    pub fn impact_factor(&self) -> f64 {
        let s = self.static_peak();
        if s == 0.0 {
            f64::NAN
        } else {
            self.dynamic_peak() / s
        }
    }
}

/// Full time histories of a single event.
#[derive(Debug, Clone, Default)]
pub struct Histories {
    pub time: Vec<f64>,
    /// Per response shape: static and dynamic values.
    pub static_values: Vec<Vec<f64>>,
    pub dynamic_values: Vec<Vec<f64>>,
    /// Per contact (flat list): force on the deck (N, downward); 0 when off the simulation window.
    pub contact_force: Vec<Vec<f64>>,
    /// Per contact: the deck surface's vertical displacement under it, φ·q (m, up; seed 004's
    /// "additional roughness"), and the road roughness r there (m); 0 off the deck (the deck
    /// term) and while the vehicle is not simulated (both).
    pub contact_deck: Vec<Vec<f64>>,
    pub contact_roughness: Vec<Vec<f64>>,
    /// (vehicle index, axle, wheel lateral offset) of each contact, for column names.
    pub contact_labels: Vec<(usize, usize, f64)>,
    /// Per vehicle: body vertical acceleration (m/s²).
    pub body_acceleration: Vec<Vec<f64>>,
    /// Bridge modal energy ½Σ(q̇² + ω²q²) (J, with mass-normalised modes).
    pub modal_energy: Vec<f64>,
    /// Per axle with a left and a right wheel: the load-transfer ratio |P_l − P_r|/(P_l + P_r)
    /// (0 while the vehicle is off the simulated road), labelled (vehicle index, axle).
    pub axle_ltr: Vec<Vec<f64>>,
    pub ltr_labels: Vec<(usize, usize)>,
    /// Per vehicle: friction utilisation |ΣH|/ΣP, lateral offset (m) and yaw (rad) of the body,
    /// and the driver-seat accelerations x, y, z in vehicle axes (m/s², unweighted).
    pub friction_utilisation: Vec<Vec<f64>>,
    pub lateral_offset: Vec<Vec<f64>>,
    pub yaw: Vec<Vec<f64>>,
    pub seat_acceleration: Vec<[Vec<f64>; 3]>,
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn peaks_follow_the_static_sign() {
        let mut p = Peaks::default();
        for (t, (s, d)) in [(0.0, 0.1), (-2.0, -2.5), (0.5, 0.9)]
            .into_iter()
            .enumerate()
        {
            p.record(t as f64, s, d);
        }
        assert_eq!(p.static_peak(), -2.0);
        assert_eq!(p.dynamic_peak(), -2.5);
        assert_eq!(p.t_dynamic_peak(), 1.0);
        assert!((p.impact_factor() - 1.25).abs() < 1e-15);
    }
}
