//! The finite-element model of a 3-D frame and its assembly into reduced sparse K and M.
//!
//! Constraints are eliminated exactly: supports remove DOFs, links (rigid links and couplings)
//! express a slave DOF through the master node's DOFs (u_s = u_m + θ_m × r for translations,
//! θ_s = θ_m for rotations). The full DOF vector is u = T q with q the reduced (free) DOFs.

use anyhow::{bail, Result};

use super::elements::{self, BeamSection};
use crate::shared::GRAVITY;

#[derive(Debug, Clone, PartialEq)]
pub enum Element {
    /// 12-DOF Euler–Bernoulli beam.
    Beam {
        nodes: [usize; 2],
        section: BeamSection,
        orientation: Option<[f64; 3]>,
    },
    /// Axial member (truss or cable). `tension` (N) gives geometric stiffness; for cables the
    /// Ernst equivalent modulus is used when `ernst` is set.
    Truss {
        nodes: [usize; 2],
        e: f64,
        a: f64,
        mass_per_length: f64,
        tension: f64,
        ernst: bool,
    },
}

/// A lumped mass at a node: translational mass (kg) and rotary inertias about X, Y, Z (kg·m²).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PointMass {
    pub node: usize,
    pub mass: f64,
    pub inertia: [f64; 3],
}

/// A rigid link or coupling: the flagged DOFs of `slave` follow `master` rigidly.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Link {
    pub master: usize,
    pub slave: usize,
    pub dofs: [bool; 6],
}

/// A 3-D frame model.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct FeModel {
    /// Node coordinates (m).
    pub nodes: Vec<[f64; 3]>,
    pub elements: Vec<Element>,
    pub masses: Vec<PointMass>,
    /// Fixed DOFs per node.
    pub supports: Vec<(usize, [bool; 6])>,
    pub links: Vec<Link>,
    /// Consistent (true) or lumped (false) element mass.
    pub consistent_mass: bool,
    /// Deck-axis nodes in increasing X: where vehicles drive and deck shapes are taken.
    pub deck: Vec<usize>,
}

/// What a full DOF is in terms of the reduced DOFs.
#[derive(Debug, Clone)]
enum DofMap {
    Free(usize),
    Fixed,
    Dep(Vec<(usize, f64)>),
}

/// The model assembled on its free DOFs.
#[derive(Debug, Clone)]
pub struct Assembled {
    pub n_free: usize,
    /// Upper and lower triangle triplets (row, col, value) of the reduced stiffness and mass.
    pub k: Vec<(usize, usize, f64)>,
    pub m: Vec<(usize, usize, f64)>,
    /// Full-DOF expansion: `t[i]` lists (reduced index, coefficient) for full DOF i.
    pub t: Vec<Vec<(usize, f64)>>,
}

impl Assembled {
    /// Linear static displacements (full DOFs) under full-DOF nodal loads `f`: K q = Tᵀ f by a
    /// sparse Cholesky factorisation, u = T q. The one static solve of the crate.
    pub fn static_solve(&self, f: &[f64]) -> Result<Vec<f64>> {
        use faer::prelude::*;
        use faer::sparse::{SparseColMat, Triplet};
        let n = self.n_free;
        let mut rhs = vec![0.0; n];
        for (i, row) in self.t.iter().enumerate() {
            for &(j, cij) in row {
                rhs[j] += cij * f[i];
            }
        }
        let trip: Vec<Triplet<usize, usize, f64>> = self
            .k
            .iter()
            .map(|&(i, j, v)| Triplet::new(i, j, v))
            .collect();
        let k = SparseColMat::<usize, f64>::try_new_from_triplets(n, n, &trip)
            .map_err(|e| anyhow::anyhow!("cannot build the sparse stiffness: {e:?}"))?;
        let llt = k.sp_cholesky(faer::Side::Lower).map_err(|_| {
            anyhow::anyhow!("the stiffness is not positive definite: the structure is a mechanism (add supports or links)")
        })?;
        let mut col = faer::Col::<f64>::from_fn(n, |i| rhs[i]);
        llt.solve_in_place(col.as_mat_mut());
        let q: Vec<f64> = (0..n).map(|i| col[i]).collect();
        Ok(self.expand(&q))
    }

    /// Full DOF vector u = T q.
    pub fn expand(&self, q: &[f64]) -> Vec<f64> {
        self.t
            .iter()
            .map(|row| row.iter().map(|&(j, c)| c * q[j]).sum())
            .collect()
    }
}

impl FeModel {
    pub fn n_dof(&self) -> usize {
        6 * self.nodes.len()
    }

    /// Checks indices, lengths and properties; errors say which element or node is wrong.
    pub fn check(&self) -> Result<()> {
        let n = self.nodes.len();
        let node_ok = |i: usize, what: &str| -> Result<()> {
            if i >= n {
                bail!("{what} refers to node {i}, but the model has {n} nodes");
            }
            Ok(())
        };
        for (k, e) in self.elements.iter().enumerate() {
            let nodes = match e {
                Element::Beam {
                    nodes, section: s, ..
                } => {
                    for (name, v) in [
                        ("E", s.e),
                        ("G", s.g),
                        ("A", s.a),
                        ("Iy", s.iy),
                        ("Iz", s.iz),
                        ("J", s.j),
                    ] {
                        if !(v > 0.0 && v.is_finite()) {
                            bail!("beam element {k}: {name} must be positive, got {v}");
                        }
                    }
                    if s.mass_per_length < 0.0 || s.mass_inertia_per_length < 0.0 {
                        bail!("beam element {k}: mass per length and mass inertia must be ≥ 0");
                    }
                    nodes
                }
                Element::Truss {
                    nodes,
                    e,
                    a,
                    mass_per_length,
                    tension,
                    ..
                } => {
                    if !(*e > 0.0 && *a > 0.0) {
                        bail!("truss element {k}: E and A must be positive");
                    }
                    if *mass_per_length < 0.0 {
                        bail!("truss element {k}: mass per length must be ≥ 0");
                    }
                    if !tension.is_finite() {
                        bail!("truss element {k}: tension is not finite");
                    }
                    nodes
                }
            };
            node_ok(nodes[0], &format!("element {k}"))?;
            node_ok(nodes[1], &format!("element {k}"))?;
            let (p, q) = (self.nodes[nodes[0]], self.nodes[nodes[1]]);
            if elements::norm([q[0] - p[0], q[1] - p[1], q[2] - p[2]]) < 1e-9 {
                bail!(
                    "element {k} has zero length (nodes {} and {})",
                    nodes[0],
                    nodes[1]
                );
            }
        }
        for m in &self.masses {
            node_ok(m.node, "point mass")?;
            if m.mass < 0.0 || m.inertia.iter().any(|&v| v < 0.0) {
                bail!("point mass at node {} is negative", m.node);
            }
        }
        for (node, _) in &self.supports {
            node_ok(*node, "support")?;
        }
        for l in &self.links {
            node_ok(l.master, "link master")?;
            node_ok(l.slave, "link slave")?;
            if l.master == l.slave {
                bail!("link from node {} to itself", l.master);
            }
        }
        Ok(())
    }

    /// Checks the deck axis: at least two nodes, increasing X, on a line parallel to X.
    pub fn check_deck(&self) -> Result<()> {
        if self.deck.len() < 2 {
            bail!("the deck needs at least two nodes along its axis");
        }
        for &i in &self.deck {
            if i >= self.nodes.len() {
                bail!(
                    "deck refers to node {i}, but the model has {} nodes",
                    self.nodes.len()
                );
            }
        }
        for w in self.deck.windows(2) {
            let (a, b) = (self.nodes[w[0]], self.nodes[w[1]]);
            if b[0] <= a[0] {
                bail!(
                    "deck nodes must have increasing X (node {} at X = {} follows X = {})",
                    w[1],
                    b[0],
                    a[0]
                );
            }
            if (b[1] - a[1]).abs() > 1e-6 || (b[2] - a[2]).abs() > 1e-6 {
                bail!(
                    "deck nodes must lie on a line parallel to X (node {} is off the axis)",
                    w[1]
                );
            }
        }
        Ok(())
    }

    /// DOF maps from supports and links; a link to a fixed or linked master resolves through it.
    fn dof_maps(&self) -> Result<(Vec<DofMap>, usize)> {
        let nd = self.n_dof();
        #[derive(Clone)]
        enum Raw {
            Free,
            Fixed,
            Dep(Vec<(usize, f64)>),
        }
        let mut raw = vec![Raw::Free; nd];
        for (node, dofs) in &self.supports {
            for d in 0..6 {
                if dofs[d] {
                    raw[6 * node + d] = Raw::Fixed;
                }
            }
        }
        for l in &self.links {
            let (pm, ps) = (self.nodes[l.master], self.nodes[l.slave]);
            let r = [ps[0] - pm[0], ps[1] - pm[1], ps[2] - pm[2]];
            let m = 6 * l.master;
            for d in 0..6 {
                if !l.dofs[d] {
                    continue;
                }
                if matches!(raw[6 * l.slave + d], Raw::Dep(_)) {
                    bail!("node {} DOF {d} is the slave of two links", l.slave);
                }
                // translation: u_s = u_m + θ_m × r
                let terms = match d {
                    0 => vec![(m, 1.0), (m + 4, r[2]), (m + 5, -r[1])],
                    1 => vec![(m + 1, 1.0), (m + 5, r[0]), (m + 3, -r[2])],
                    2 => vec![(m + 2, 1.0), (m + 3, r[1]), (m + 4, -r[0])],
                    _ => vec![(m + d, 1.0)],
                };
                let terms = terms
                    .into_iter()
                    .filter(|&(_, c): &(usize, f64)| c != 0.0)
                    .collect();
                if !matches!(raw[6 * l.slave + d], Raw::Fixed) {
                    raw[6 * l.slave + d] = Raw::Dep(terms);
                }
            }
        }
        let mut maps = Vec::with_capacity(nd);
        let mut n_free = 0;
        for r in &raw {
            maps.push(match r {
                Raw::Free => {
                    n_free += 1;
                    DofMap::Free(n_free - 1)
                }
                Raw::Fixed => DofMap::Fixed,
                Raw::Dep(t) => DofMap::Dep(t.clone()),
            });
        }
        // Resolve dependencies on dependent DOFs (chains of links), with a depth limit for cycles.
        fn resolve(maps: &[DofMap], i: usize, depth: usize) -> Result<Vec<(usize, f64)>> {
            if depth > 64 {
                bail!("links form a cycle through DOF {i}");
            }
            Ok(match &maps[i] {
                DofMap::Free(j) => vec![(*j, 1.0)],
                DofMap::Fixed => vec![],
                DofMap::Dep(terms) => {
                    let mut out: Vec<(usize, f64)> = Vec::new();
                    for &(k, c) in terms {
                        for (j, cj) in resolve(maps, k, depth + 1)? {
                            match out.iter_mut().find(|(jj, _)| *jj == j) {
                                Some(e) => e.1 += c * cj,
                                None => out.push((j, c * cj)),
                            }
                        }
                    }
                    out
                }
            })
        }
        let resolved: Vec<Vec<(usize, f64)>> = (0..nd)
            .map(|i| resolve(&maps, i, 0))
            .collect::<Result<_>>()?;
        let maps = resolved.into_iter().map(DofMap::Dep).collect();
        Ok((maps, n_free))
    }

    /// Assembles the reduced stiffness and mass (triplets, both triangles).
    pub fn assemble(&self) -> Result<Assembled> {
        self.check()?;
        let (maps, n_free) = self.dof_maps()?;
        if n_free == 0 {
            bail!("every DOF of the model is fixed");
        }
        let t: Vec<Vec<(usize, f64)>> = maps
            .into_iter()
            .map(|m| {
                if let DofMap::Dep(v) = m {
                    v
                } else {
                    unreachable!()
                }
            })
            .collect();
        let mut k = Vec::new();
        let mut m = Vec::new();
        let scatter = |out: &mut Vec<(usize, usize, f64)>,
                       dofs: &[usize],
                       a: &dyn Fn(usize, usize) -> f64| {
            for (p, &i) in dofs.iter().enumerate() {
                for (q, &j) in dofs.iter().enumerate() {
                    let v = a(p, q);
                    if v == 0.0 {
                        continue;
                    }
                    for &(ri, ci) in &t[i] {
                        for &(rj, cj) in &t[j] {
                            out.push((ri, rj, ci * cj * v));
                        }
                    }
                }
            }
        };
        for e in &self.elements {
            match e {
                Element::Beam {
                    nodes,
                    section,
                    orientation,
                } => {
                    let (r, l) = elements::beam_axes(
                        self.nodes[nodes[0]],
                        self.nodes[nodes[1]],
                        *orientation,
                    );
                    let kg = elements::to_global(&elements::beam_stiffness_local(section, l), &r);
                    let mg = elements::to_global(
                        &elements::beam_mass_local(section, l, self.consistent_mass),
                        &r,
                    );
                    let dofs: Vec<usize> = (0..12).map(|i| 6 * nodes[i / 6] + i % 6).collect();
                    scatter(&mut k, &dofs, &|p, q| kg[p][q]);
                    scatter(&mut m, &dofs, &|p, q| mg[p][q]);
                }
                Element::Truss {
                    nodes,
                    e,
                    a,
                    mass_per_length,
                    tension,
                    ernst,
                } => {
                    let (p1, p2) = (self.nodes[nodes[0]], self.nodes[nodes[1]]);
                    let lh = ((p2[0] - p1[0]).powi(2) + (p2[1] - p1[1]).powi(2)).sqrt();
                    let e_eff = if *ernst && *tension > 0.0 {
                        elements::ernst_modulus(*e, *a, mass_per_length * GRAVITY, lh, *tension)
                    } else {
                        *e
                    };
                    let kt = elements::truss_stiffness(p1, p2, e_eff * a, *tension);
                    let dofs: Vec<usize> = (0..6).map(|i| 6 * nodes[i / 3] + i % 3).collect();
                    scatter(&mut k, &dofs, &|p, q| kt[p][q]);
                    let l = elements::norm([p2[0] - p1[0], p2[1] - p1[1], p2[2] - p1[2]]);
                    let half = mass_per_length * l / 2.0;
                    scatter(&mut m, &dofs, &|p, q| if p == q { half } else { 0.0 });
                }
            }
        }
        for pm in &self.masses {
            let dofs: Vec<usize> = (0..6).map(|d| 6 * pm.node + d).collect();
            let diag = [
                pm.mass,
                pm.mass,
                pm.mass,
                pm.inertia[0],
                pm.inertia[1],
                pm.inertia[2],
            ];
            scatter(&mut m, &dofs, &|p, q| if p == q { diag[p] } else { 0.0 });
        }
        Ok(Assembled { n_free, k, m, t })
    }

    /// Nodal dead loads (full DOF vector, N): the weight of every element (half at each end) and
    /// point mass, and the tension of every axial member as equal and opposite forces pulling its
    /// two ends together (its initial stress). At a node whose dead-load state is in equilibrium
    /// the entries are zero; elsewhere they are the loads the structure carries elastically.
    pub fn dead_loads(&self) -> Vec<f64> {
        let mut f = vec![0.0; self.n_dof()];
        for e in &self.elements {
            let (nodes, mu, tension) = match e {
                Element::Beam { nodes, section, .. } => (nodes, section.mass_per_length, 0.0),
                Element::Truss {
                    nodes,
                    mass_per_length,
                    tension,
                    ..
                } => (nodes, *mass_per_length, *tension),
            };
            let (p, q) = (self.nodes[nodes[0]], self.nodes[nodes[1]]);
            let d = [q[0] - p[0], q[1] - p[1], q[2] - p[2]];
            let l = elements::norm(d);
            for &nd in nodes {
                f[6 * nd + 2] -= mu * GRAVITY * l / 2.0;
            }
            for i in 0..3 {
                f[6 * nodes[0] + i] += tension * d[i] / l;
                f[6 * nodes[1] + i] -= tension * d[i] / l;
            }
        }
        for pm in &self.masses {
            f[6 * pm.node + 2] -= pm.mass * GRAVITY;
        }
        f
    }

    /// Linear static displacements (full DOF vector) under the nodal loads `f` (full DOF
    /// vector): assembles and solves K q = Tᵀ f ([`Assembled::static_solve`]).
    pub fn static_displacements(&self, f: &[f64]) -> Result<Vec<f64>> {
        self.assemble()?.static_solve(f)
    }

    /// Total mass of elements and point masses (kg).
    pub fn total_mass(&self) -> f64 {
        let mut total: f64 = self.masses.iter().map(|m| m.mass).sum();
        for e in &self.elements {
            let (nodes, mu) = match e {
                Element::Beam { nodes, section, .. } => (nodes, section.mass_per_length),
                Element::Truss {
                    nodes,
                    mass_per_length,
                    ..
                } => (nodes, *mass_per_length),
            };
            let (p, q) = (self.nodes[nodes[0]], self.nodes[nodes[1]]);
            total += mu * elements::norm([q[0] - p[0], q[1] - p[1], q[2] - p[2]]);
        }
        total
    }
}
