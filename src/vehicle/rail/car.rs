//! The 4-axle rail car (seed 002 Fig. 1): a car body, two bogies and four wheelsets, 23 DOF.
//!
//! DOFs (vehicle axes of `vehicle`: x forward, y left, z up; roll φ left side up, yaw ψ nose
//! left, pitch θ nose up), motions about the static equilibrium on a straight track:
//! - body 0–4 and bogies 5–9 (front), 10–14 (rear): `y, z, φ, ψ, θ` each;
//! - wheelsets 15–16, 17–18 (front bogie, front first), 19–20, 21–22: `y, ψ` each. Their vertical
//!   motion and roll follow the rails (no jump, seed 002's assumption):
//!   `z_w = (z_L + z_R)/2`, `φ_w = (z_L − z_R)/(2b)`; they do not pitch.
//!   The axle roll `λΔy/b` of the cone is left out of the suspension kinematics (it moves the
//!   axleboxes by ±d_p λΔy/b, a fraction d_p λ/b ≈ 0.07 of the lateral motion; `docs/rail.md`).
//!
//! Suspensions are linear spring–dashpot triples (x, y, z) between points of two bodies:
//! primary at every axlebox (±d_p, height h_p), secondary at every bogie side (±d_s, height
//! h_s). Point P = (p_x, p_y, p_z) of a rigid body (relative to its centre of mass) moves by
//! `u_x = −p_y ψ − p_z θ`, `u_y = y − p_z φ + p_x ψ`, `u_z = z + p_y φ + p_x θ`.
//!
//! Assembly: on the 35 coordinates of seven free bodies the suspensions give symmetric K_e, C_e
//! and the masses a diagonal M_e. With `q_e = S q + R r` (r the rail heights under the wheelsets,
//! 8 numbers) the car's equation is
//!
//! `M q̈ + (C_s + C_w(V)) q̇ + (K_s + K_w) q = −SᵀK_e R r − SᵀC_e R ṙ + f_w(r) + f_flange + f_ext`,
//!
//! `M = SᵀM_e S`, `K_s = SᵀK_e S`, `C_s = SᵀC_e S`, `K_w`, `C_w`, `f_w` the wheelset contact law
//! (`contact::WheelsetContact`). The constrained rows of the same equations give the contact
//! forces that hold each wheelset on the rails, hence the wheel loads. Independent cars: the
//! seed's vehicles have no longitudinal DOF, so no coupler acts (`docs/rail.md`).

use serde::{Deserialize, Serialize};

use crate::linalg::DMat;
use crate::shared::error::{positive, KeyError};
use crate::shared::GRAVITY;

use super::contact::{RailInput, WheelRail, WheelsetContact};

/// DOFs of the car.
pub const N_DOF: usize = 23;
/// Coordinates of the seven free bodies (5 each).
const N_EXT: usize = 35;
/// Rail heights under the car: (left, right) for each of the four wheelsets.
pub const N_RAIL: usize = 8;
/// First DOF of the body and of each bogie; within a body: y, z, φ, ψ, θ.
pub const BODY: usize = 0;
pub const BOGIE: [usize; 2] = [5, 10];
/// First DOF (`y`, then `ψ`) of each wheelset, front to rear.
pub const WHEELSET: [usize; 4] = [15, 17, 19, 21];
/// Offsets inside a 5-DOF body.
pub const Y: usize = 0;
pub const Z: usize = 1;
pub const ROLL: usize = 2;
pub const YAW: usize = 3;
pub const PITCH: usize = 4;

/// A rigid body: mass (kg), moments of inertia about its centre of mass (kg·m²) and the height of
/// that centre above the rail top (m).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RigidBody {
    pub mass: f64,
    pub roll_inertia: f64,
    pub pitch_inertia: f64,
    pub yaw_inertia: f64,
    pub height: f64,
}

/// A wheelset: mass (kg), roll and yaw inertia (kg·m²). Its centre is at the wheel radius.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Wheelset {
    pub mass: f64,
    pub roll_inertia: f64,
    pub yaw_inertia: f64,
}

/// One suspension stage: a spring–dashpot triple per spring position (axlebox or bogie side),
/// stiffness (N/m) and damping (N·s/m) along x, y, z, at ±`half_spacing` laterally and
/// `height` above the rail top (m).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Suspension {
    pub k: [f64; 3],
    pub c: [f64; 3],
    pub half_spacing: f64,
    pub height: f64,
}

/// Parameters of a 4-axle car (SI units; positions in `docs/rail.md` §Model).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RailCarParams {
    pub name: String,
    pub body: RigidBody,
    pub bogie: RigidBody,
    pub wheelset: Wheelset,
    /// Half the distance between the bogie centres l_c (m).
    pub bogie_half_spacing: f64,
    /// Half the bogie wheelbase l_t (m).
    pub wheelbase_half: f64,
    /// Per axlebox (two per wheelset).
    pub primary: Suspension,
    /// Per bogie side (two per bogie).
    pub secondary: Suspension,
    pub wheel_rail: WheelRail,
    /// The geometric stiffness of the preloaded suspension springs and the wheel loads' shift
    /// with the wheelset (docs/rail.md §Geometric stiffness); default true. false: the linear
    /// suspension model of the first validation (part 1).
    #[serde(default = "yes")]
    pub geometric_stiffness: bool,
    /// Kalker's spin creep in the wheel–rail law (f₂₃, f₃₃; docs/rail.md §Wheel–rail contact);
    /// default true. false: the lateral and longitudinal creep alone, the model before spin
    /// creep bit for bit.
    #[serde(default = "yes")]
    pub spin_creep: bool,
}

fn yes() -> bool {
    true
}

impl RailCarParams {
    /// A typical metro / light-rail car (B-type size, loaded), every value an estimate of the
    /// usual range (`docs/rail.md` §Parameters).
    pub fn metro() -> Self {
        Self {
            name: "metro".into(),
            body: RigidBody {
                mass: 35_000.0,
                roll_inertia: 6.0e4,
                pitch_inertia: 1.2e6,
                yaw_inertia: 1.2e6,
                height: 1.6,
            },
            bogie: RigidBody {
                mass: 3_000.0,
                roll_inertia: 2_000.0,
                pitch_inertia: 2_400.0,
                yaw_inertia: 3_200.0,
                height: 0.6,
            },
            wheelset: Wheelset {
                mass: 1_400.0,
                roll_inertia: 800.0,
                yaw_inertia: 800.0,
            },
            bogie_half_spacing: 6.3,
            wheelbase_half: 1.1,
            primary: Suspension {
                k: [12.0e6, 5.0e6, 1.2e6],
                c: [0.0, 0.0, 10.0e3],
                half_spacing: 1.0,
                height: 0.42,
            },
            secondary: Suspension {
                k: [0.15e6, 0.15e6, 0.4e6],
                c: [0.0, 30.0e3, 20.0e3],
                half_spacing: 1.0,
                height: 0.9,
            },
            wheel_rail: WheelRail::default(),
            geometric_stiffness: true,
            spin_creep: true,
        }
    }

    /// The static load of one axle (N): a quarter of the body, half a bogie and the wheelset
    /// (the car is symmetric, so the four axle loads are equal).
    pub fn axle_load(&self) -> f64 {
        GRAVITY * (0.25 * self.body.mass + 0.5 * self.bogie.mass + self.wheelset.mass)
    }

    /// Total mass (kg).
    pub fn total_mass(&self) -> f64 {
        self.body.mass + 2.0 * self.bogie.mass + 4.0 * self.wheelset.mass
    }

    /// Checks every value; the key is written `car.<table>.<key>`.
    pub fn validate(&self) -> Result<(), KeyError> {
        let n = |k: &'static str| format!("`{k}` of rail car `{}`", self.name);
        for (key, b) in [("body", &self.body), ("bogie", &self.bogie)] {
            for (k, v) in [
                ("mass", b.mass),
                ("roll_inertia", b.roll_inertia),
                ("pitch_inertia", b.pitch_inertia),
                ("yaw_inertia", b.yaw_inertia),
                ("height", b.height),
            ] {
                positive(&n, k, v, key)?;
            }
        }
        let w = &self.wheelset;
        positive(&n, "mass", w.mass, "wheelset, kg")?;
        positive(&n, "roll_inertia", w.roll_inertia, "wheelset, kg·m²")?;
        positive(&n, "yaw_inertia", w.yaw_inertia, "wheelset, kg·m²")?;
        positive(&n, "bogie_half_spacing", self.bogie_half_spacing, "m")?;
        positive(&n, "wheelbase_half", self.wheelbase_half, "m")?;
        if self.wheelbase_half >= self.bogie_half_spacing {
            return Err(KeyError::new(
                "wheelbase_half",
                format!(
                    "{} = {} m must be below `bogie_half_spacing` = {} m (the wheelsets of the \
                     two bogies would overlap)",
                    n("wheelbase_half"),
                    self.wheelbase_half,
                    self.bogie_half_spacing
                ),
            ));
        }
        for (key, s) in [("primary", &self.primary), ("secondary", &self.secondary)] {
            if s.k
                .iter()
                .chain(&s.c)
                .any(|v| !(v.is_finite() && *v >= 0.0))
            {
                return Err(KeyError::new(
                    "k",
                    format!(
                        "{} and `c` of the {key} suspension must be ≥ 0 (N/m, N·s/m): {:?}, {:?}",
                        n("k"),
                        s.k,
                        s.c
                    ),
                ));
            }
            positive(&n, "half_spacing", s.half_spacing, key)?;
            positive(&n, "height", s.height, key)?;
        }
        self.wheel_rail.validate_named(&n)
    }
}

/// Row of the point `p` = (p_x, p_y, p_z) of a 5-DOF rigid body: u_d = Σ_j T[d][j] q_j.
fn point_rows(p: [f64; 3]) -> [[f64; 5]; 3] {
    let [px, py, pz] = p;
    [
        [0.0, 0.0, 0.0, -py, -pz],
        [1.0, 0.0, -pz, px, 0.0],
        [0.0, 1.0, py, 0.0, px],
    ]
}

/// Adds to `k` (on the 35 coordinates) the geometric stiffness of a vertical spring carrying the
/// compressive preload `n` (N) from the point `pa` of the upper body `a` to the point `pb` of the
/// lower body `b` (each relative to its centre of mass; the points coincide at rest). The preload
/// acts on `a` at its material point A and on `b` at the point under A's current position, so the
/// pair keeps one line of action (the spring's lateral P-Δ term −n/L is part of its measured
/// lateral stiffness). With ω = (φ, −θ, ψ) the second-order rise of a body point p is
/// `½[ψφ p_x − ψθ p_y − p_z(φ² + θ²)]`; the generalised forces are `Q_a = n ∂²z_A/∂q_a² q_a`,
/// `Q_b = −n ∂²z_B/∂q_b² q_b − n (s_y e_φ + s_x e_θ)` with s the horizontal offset of A from B;
/// K_g = −∂Q/∂q. Summed over a body's springs this is the −m g (h − h_spring) φ of the gravity
/// moment, and the moved weight m g s reaches the lower body's wheel loads.
fn add_geometric(k: &mut DMat, a: usize, pa: [f64; 3], b: usize, pb: [f64; 3], n: f64) {
    let (oa, ob) = (5 * a, 5 * b);
    for (o, p, sign) in [(oa, pa, 1.0), (ob, pb, -1.0)] {
        let m = sign * n;
        let [px, py, pz] = p;
        k[(o + ROLL, o + ROLL)] += m * pz;
        k[(o + PITCH, o + PITCH)] += m * pz;
        for (i, j, v) in [(ROLL, YAW, -0.5 * px), (PITCH, YAW, 0.5 * py)] {
            k[(o + i, o + j)] += m * v;
            k[(o + j, o + i)] += m * v;
        }
    }
    let (ta, tb) = (point_rows(pa), point_rows(pb));
    for (row, d) in [(ROLL, 1), (PITCH, 0)] {
        for j in 0..5 {
            k[(ob + row, oa + j)] += n * ta[d][j];
            k[(ob + row, ob + j)] -= n * tb[d][j];
        }
    }
}

/// Where coordinate `e` of the 35 lands in q (free) or in r (a wheelset's z or φ, or its pitch
/// which is held at zero).
#[derive(Clone, Copy)]
enum Map {
    Free(usize),
    /// `Σ w_i r_i`: the rail-height combination of wheelset i's z (½, ½) or φ (±1/(2b)).
    Rail(usize, f64, f64),
    Fixed,
}

fn map(e: usize, b: f64) -> Map {
    if e < 15 {
        return Map::Free(e);
    }
    let w = (e - 15) / 5;
    match (e - 15) % 5 {
        Y => Map::Free(WHEELSET[w]),
        YAW => Map::Free(WHEELSET[w] + 1),
        Z => Map::Rail(w, 0.5, 0.5),
        ROLL => Map::Rail(w, 0.5 / b, -0.5 / b),
        _ => Map::Fixed,
    }
}

/// The car's constant matrices, its contact law and what the wheel loads need.
#[derive(Debug, Clone)]
pub struct RailCar {
    pub params: RailCarParams,
    /// Diagonal mass matrix (kg, kg·m²).
    pub m: DMat,
    /// Suspension stiffness and damping on q (symmetric).
    pub k_s: DMat,
    pub c_s: DMat,
    /// Input matrices: force on q per rail height (`−SᵀK_e R`, N/m) and rate (`−SᵀC_e R`).
    pub k_r: DMat,
    pub c_r: DMat,
    /// The wheelset law under the static axle load.
    pub contact: WheelsetContact,
    /// Rows of K_e and C_e of each wheelset's z and φ on (q, r): the suspension force the
    /// contact must balance. `react_k[w][0]` is z, `[1]` is φ; each has N_DOF + N_RAIL entries.
    react_k: [[Vec<f64>; 2]; 4],
    react_c: [[Vec<f64>; 2]; 4],
}

/// Position of wheelset `w` relative to the car centre (m, + forward).
pub fn wheelset_x(p: &RailCarParams, w: usize) -> f64 {
    let bogie = if w < 2 { 1.0 } else { -1.0 };
    let axle = if w % 2 == 0 { 1.0 } else { -1.0 };
    bogie * p.bogie_half_spacing + axle * p.wheelbase_half
}

impl RailCar {
    /// Assembles the car (validate the parameters first: an invalid car is an error).
    pub fn new(params: &RailCarParams) -> Result<Self, KeyError> {
        params.validate()?;
        let p = params;
        let b = p.wheel_rail.contact_half_distance;
        let r0 = p.wheel_rail.wheel_radius;
        // Extended mass diagonal and suspensions on the 35 coordinates.
        let mut m_e = [0.0; N_EXT];
        let bodies = [&p.body, &p.bogie, &p.bogie];
        for (i, bd) in bodies.iter().enumerate() {
            m_e[5 * i..5 * i + 5].copy_from_slice(&[
                bd.mass,
                bd.mass,
                bd.roll_inertia,
                bd.yaw_inertia,
                bd.pitch_inertia,
            ]);
        }
        for w in 0..4 {
            let ws = &p.wheelset;
            // pitch is held: its inertia never enters (any positive value)
            m_e[15 + 5 * w..20 + 5 * w].copy_from_slice(&[
                ws.mass,
                ws.mass,
                ws.roll_inertia,
                ws.yaw_inertia,
                1.0,
            ]);
        }
        let mut k_e = DMat::zeros(N_EXT, N_EXT);
        let mut c_e = DMat::zeros(N_EXT, N_EXT);
        // the vertical preload of each spring: the secondary carries a quarter of the body, the
        // primary an eighth of it and a quarter of its bogie
        let preload_sec = GRAVITY * p.body.mass / 4.0;
        let preload_pri = GRAVITY * (p.body.mass / 8.0 + p.bogie.mass / 4.0);
        let mut k_g = DMat::zeros(N_EXT, N_EXT);
        let geometric = p.geometric_stiffness;
        let mut spring = |a: usize, pa: [f64; 3], bb: usize, pb: [f64; 3], s: &Suspension| {
            if geometric {
                let n = if a == 0 { preload_sec } else { preload_pri };
                add_geometric(&mut k_g, a, pa, bb, pb, n);
            }
            let (ta, tb) = (point_rows(pa), point_rows(pb));
            for d in 0..3 {
                // deflection row g on the 35 coordinates: u_d(A) − u_d(B)
                let mut g = [0.0; N_EXT];
                for j in 0..5 {
                    g[5 * a + j] += ta[d][j];
                    g[5 * bb + j] -= tb[d][j];
                }
                for i in 0..N_EXT {
                    for j in 0..N_EXT {
                        k_e[(i, j)] += s.k[d] * g[i] * g[j];
                        c_e[(i, j)] += s.c[d] * g[i] * g[j];
                    }
                }
            }
        };
        let (sec, pri) = (&p.secondary, &p.primary);
        for t in 0..2 {
            let xt = if t == 0 {
                p.bogie_half_spacing
            } else {
                -p.bogie_half_spacing
            };
            for side in [1.0, -1.0] {
                let ys = side * sec.half_spacing;
                spring(
                    0,
                    [xt, ys, sec.height - p.body.height],
                    1 + t,
                    [0.0, ys, sec.height - p.bogie.height],
                    sec,
                );
            }
            for a in 0..2 {
                let w = 2 * t + a;
                let xa = if a == 0 {
                    p.wheelbase_half
                } else {
                    -p.wheelbase_half
                };
                for side in [1.0, -1.0] {
                    let yp = side * pri.half_spacing;
                    spring(
                        1 + t,
                        [xa, yp, pri.height - p.bogie.height],
                        3 + w,
                        [0.0, yp, pri.height - r0],
                        pri,
                    );
                }
            }
        }
        if geometric {
            k_e.add_scaled(1.0, &k_g);
        }
        // Partition q_e = S q + R r.
        let maps: Vec<Map> = (0..N_EXT).map(|e| map(e, b)).collect();
        // column vectors of S (index into q) and R (index into r) per coordinate
        let coef = |e: usize| -> (Option<usize>, [(usize, f64); 2]) {
            match maps[e] {
                Map::Free(i) => (Some(i), [(0, 0.0), (0, 0.0)]),
                Map::Rail(w, wl, wr) => (None, [(2 * w, wl), (2 * w + 1, wr)]),
                Map::Fixed => (None, [(0, 0.0), (0, 0.0)]),
            }
        };
        let project = |a: &DMat| -> (DMat, DMat) {
            // SᵀA S and −SᵀA R
            let mut aq = DMat::zeros(N_DOF, N_DOF);
            let mut ar = DMat::zeros(N_DOF, N_RAIL);
            for i in 0..N_EXT {
                let Some(qi) = coef(i).0 else { continue };
                for j in 0..N_EXT {
                    let v = a[(i, j)];
                    if v == 0.0 {
                        continue;
                    }
                    let (qj, rj) = coef(j);
                    if let Some(qj) = qj {
                        aq[(qi, qj)] += v;
                    }
                    for (ri, wi) in rj {
                        ar[(qi, ri)] -= v * wi;
                    }
                }
            }
            (aq, ar)
        };
        let (k_s, k_r) = project(&k_e);
        let (c_s, c_r) = project(&c_e);
        let mut m = DMat::zeros(N_DOF, N_DOF);
        for e in 0..N_EXT {
            if let Map::Free(i) = maps[e] {
                m[(i, i)] = m_e[e];
            }
        }
        // Reaction rows of each wheelset's z and φ on (q, r).
        let reaction = |a: &DMat, e: usize| -> Vec<f64> {
            let mut row = vec![0.0; N_DOF + N_RAIL];
            for j in 0..N_EXT {
                let v = a[(e, j)];
                let (qj, rj) = coef(j);
                if let Some(qj) = qj {
                    row[qj] += v;
                }
                for (ri, wi) in rj {
                    row[N_DOF + ri] += v * wi;
                }
            }
            row
        };
        let rows = |a: &DMat| -> [[Vec<f64>; 2]; 4] {
            std::array::from_fn(|w| [reaction(a, 15 + 5 * w + Z), reaction(a, 15 + 5 * w + ROLL)])
        };
        let contact = WheelsetContact::new(&p.wheel_rail, p.axle_load())?;
        let contact = if p.spin_creep {
            contact
        } else {
            contact.without_spin()
        };
        Ok(Self {
            params: p.clone(),
            m,
            react_k: rows(&k_e),
            react_c: rows(&c_e),
            k_s,
            c_s,
            k_r,
            c_r,
            contact,
        })
    }

    /// Names of the 23 DOFs.
    pub fn dof_names() -> Vec<String> {
        let mut out = Vec::with_capacity(N_DOF);
        for body in ["body", "bogie1", "bogie2"] {
            for d in ["y", "z", "roll", "yaw", "pitch"] {
                out.push(format!("{body}_{d}"));
            }
        }
        for w in 1..=4 {
            out.push(format!("wheelset{w}_y"));
            out.push(format!("wheelset{w}_yaw"));
        }
        out
    }

    /// Full stiffness and damping at speed `v` (m/s, > 0): suspensions plus the wheelset
    /// contact law. K is not symmetric.
    pub fn matrices(&self, v: f64) -> (DMat, DMat) {
        let mut k = self.k_s.clone();
        let mut c = self.c_s.clone();
        let (kw, cw) = self.contact.matrices(v);
        for &w in &WHEELSET {
            for i in 0..2 {
                for j in 0..2 {
                    k[(w + i, w + j)] += kw[i][j];
                    c[(w + i, w + j)] += cw[i][j];
                }
            }
        }
        (k, c)
    }

    /// The rail heights r (and their rates) of the four wheelsets in the order of `k_r`.
    fn rail_vectors(rails: &[RailInput; 4]) -> ([f64; N_RAIL], [f64; N_RAIL]) {
        let mut r = [0.0; N_RAIL];
        let mut rd = [0.0; N_RAIL];
        for (w, ri) in rails.iter().enumerate() {
            r[2 * w..2 * w + 2].copy_from_slice(&ri.z);
            rd[2 * w..2 * w + 2].copy_from_slice(&ri.z_rate);
        }
        (r, rd)
    }

    /// Adds to `f` (length 23) the forces the rails impose at speed `v`: the suspensions' share
    /// of the rail heights and rates, the contact law's alignment, cant and support-velocity
    /// terms, and the flange springs at the wheelsets' current lateral positions `q`.
    pub fn add_rail_forces(&self, v: f64, q: &[f64], rails: &[RailInput; 4], f: &mut [f64]) {
        let (r, rd) = Self::rail_vectors(rails);
        self.k_r.mul_vec_add(&r, f);
        self.c_r.mul_vec_add(&rd, f);
        let wr = &self.params.wheel_rail;
        for (w, rail) in rails.iter().enumerate() {
            let i = WHEELSET[w];
            let [fy, mz] = self.contact.input_forces(v, rail);
            let fl = wr.flange_forces([q[i] - rail.y[0], q[i] - rail.y[1]]);
            f[i] += fy + fl[0] + fl[1];
            f[i + 1] += mz;
        }
    }

    /// The wheel–rail forces of every wheel at one instant, from the state (q, q̇) and the
    /// rails (see [`WheelForces`]). The mass matrix is diagonal, so the free DOFs'
    /// accelerations do not enter the wheelsets' constrained rows; the rails' do.
    pub fn wheel_forces(
        &self,
        v: f64,
        q: &[f64],
        qd: &[f64],
        rails: &[RailInput; 4],
    ) -> [WheelForces; 4] {
        let (r, rd) = Self::rail_vectors(rails);
        let p = &self.params;
        let b = p.wheel_rail.contact_half_distance;
        let r0 = p.wheel_rail.wheel_radius;
        let w0 = self.contact.axle_load;
        let dot = |row: &[f64], x: &[f64], xr: &[f64]| -> f64 {
            row[..N_DOF].iter().zip(x).map(|(a, b)| a * b).sum::<f64>()
                + row[N_DOF..].iter().zip(xr).map(|(a, b)| a * b).sum::<f64>()
        };
        std::array::from_fn(|w| {
            let rail = &rails[w];
            let i = WHEELSET[w];
            let creep =
                self.contact
                    .lateral_forces_per_wheel(v, q[i], qd[i], q[i + 1], qd[i + 1], rail);
            let fl = p
                .wheel_rail
                .flange_forces([q[i] - rail.y[0], q[i] - rail.y[1]]);
            let lateral = [creep[0] + fl[0], creep[1] + fl[1]];
            let h = lateral[0] + lateral[1];
            // Constrained rows: contact force = inertia + suspension force on the wheelset.
            let zdd = 0.5 * (rail.z_acc[0] + rail.z_acc[1]);
            let phidd = 0.5 * (rail.z_acc[0] - rail.z_acc[1]) / b;
            let rz = p.wheelset.mass * zdd
                + dot(&self.react_k[w][0], q, &r)
                + dot(&self.react_c[w][0], qd, &rd);
            let rphi = p.wheelset.roll_inertia * phidd
                + dot(&self.react_k[w][1], q, &r)
                + dot(&self.react_c[w][1], qd, &rd);
            let sum = w0 + rz;
            // the wheels bear on the rails: with the geometric terms their loads act at ±b
            // about the rails' centreline, Δy from the wheelset's centre (W Δy/b, linearised)
            let diff = if p.geometric_stiffness {
                (rphi - r0 * h + w0 * (q[i] - 0.5 * (rail.y[0] + rail.y[1]))) / b
            } else {
                (rphi - r0 * h) / b
            };
            WheelForces {
                vertical: [0.5 * (sum + diff), 0.5 * (sum - diff)],
                lateral,
            }
        })
    }

    /// Largest real part (1/s) of the eigenvalues of the car on a rigid straight track at speed
    /// `v`: negative when every motion decays. Eigenvalues of the first-order state matrix
    /// `[[0, I], [−M⁻¹K, −M⁻¹C]]` (faer's dense non-symmetric eigen-decomposition).
    pub fn max_growth_rate(&self, v: f64) -> f64 {
        let (k, c) = self.matrices(v);
        let n = N_DOF;
        let a = faer::Mat::<f64>::from_fn(2 * n, 2 * n, |i, j| {
            if i < n {
                if j == n + i {
                    1.0
                } else {
                    0.0
                }
            } else {
                let r = i - n;
                let inv_m = 1.0 / self.m[(r, r)];
                if j < n {
                    -k[(r, j)] * inv_m
                } else {
                    -c[(r, j - n)] * inv_m
                }
            }
        });
        a.eigenvalues()
            .map(|ev| ev.iter().map(|z| z.re).fold(f64::NEG_INFINITY, f64::max))
            .unwrap_or(f64::NAN)
    }

    /// The linear critical speed (m/s): the lowest speed in `[v_lo, v_hi]` at which the
    /// least-damped eigenvalue crosses zero, located on a grid of `steps` speeds and refined by
    /// bisection to `tol` m/s. `None` when the car is stable over the whole range (or unstable
    /// at `v_lo`).
    pub fn critical_speed(&self, v_lo: f64, v_hi: f64, steps: usize, tol: f64) -> Option<f64> {
        let unstable = |v: f64| self.max_growth_rate(v) > 0.0;
        if unstable(v_lo) {
            return None;
        }
        let mut lo = v_lo;
        for s in 1..=steps.max(1) {
            let hi = v_lo + (v_hi - v_lo) * s as f64 / steps.max(1) as f64;
            if unstable(hi) {
                let mut hi = hi;
                while hi - lo > tol {
                    let mid = 0.5 * (lo + hi);
                    if unstable(mid) {
                        hi = mid;
                    } else {
                        lo = mid;
                    }
                }
                return Some(0.5 * (lo + hi));
            }
            lo = hi;
        }
        None
    }
}

/// The contact forces of one wheelset's two wheels (index 0 left, 1 right).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct WheelForces {
    /// Vertical wheel loads P (N, compression positive): static share plus the force that holds
    /// the wheelset on the rails.
    pub vertical: [f64; 2],
    /// Lateral force of the rail on the wheel Q (N, +y): lateral creep and gravitational halves,
    /// that wheel's spin creep force (with its static part f₂₃ sin δ/r₀ outwards) and its flange
    /// force. Their sum is the wheelset (track-shifting) force.
    pub lateral: [f64; 2],
}
