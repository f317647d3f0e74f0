//! The coupled state: everything a step needs from the step before, apart from the steppers'
//! parameters and scratch.

/// State of the bridge, the vehicles, the contacts and the lag states at time `t`.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct State {
    /// Time (s).
    pub t: f64,
    /// Modal displacements, velocities and accelerations of the bridge (N each).
    pub q: Vec<f64>,
    pub qd: Vec<f64>,
    pub qdd: Vec<f64>,
    /// Vehicle DOFs of all placements about static equilibrium, placement i from
    /// `Kinematics::instances[i].first_dof`.
    pub u: Vec<f64>,
    pub ud: Vec<f64>,
    pub udd: Vec<f64>,
    /// Contact forces on the deck (N), flat contact list: the vertical force P (downward) of
    /// every contact, then the lateral force H (+Y) of every contact. Meaningful for the
    /// contacts in the simulation (`active`); a contact entering it starts from its static load.
    pub p: Vec<f64>,
    /// The contact forces of the step before (the static load for a contact that entered in the
    /// last step) and whether each contact was in the simulation at `t`: the partitioned
    /// iteration's predictor extrapolates from them.
    pub p_prev: Vec<f64>,
    pub active: Vec<bool>,
    /// Lag states y_l (N per lag, lag after lag).
    pub y: Vec<f64>,
}

/// Sizes of a state: modes, vehicle DOFs, contacts, lags.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Sizes {
    pub modes: usize,
    pub vehicle_dofs: usize,
    pub contacts: usize,
    pub lags: usize,
}

impl State {
    /// A zero state at time t of the given sizes, built on the allocations of `self`.
    pub fn reset(mut self, t: f64, n: Sizes) -> Self {
        self.t = t;
        for (v, len) in [
            (&mut self.q, n.modes),
            (&mut self.qd, n.modes),
            (&mut self.qdd, n.modes),
            (&mut self.u, n.vehicle_dofs),
            (&mut self.ud, n.vehicle_dofs),
            (&mut self.udd, n.vehicle_dofs),
            (&mut self.p, 2 * n.contacts),
            (&mut self.p_prev, 2 * n.contacts),
            (&mut self.y, n.lags * n.modes),
        ] {
            zero(v, len);
        }
        self.active.clear();
        self.active.resize(n.contacts, false);
        self
    }
}

/// Resizes `v` to n zeros, keeping its allocation.
pub fn zero(v: &mut Vec<f64>, n: usize) {
    v.clear();
    v.resize(n, 0.0);
}
