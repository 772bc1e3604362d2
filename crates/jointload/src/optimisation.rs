//! Muscle forces by static optimisation: the tensions that meet the joint torques of a
//! recorded motion at the least activation cost.
//!
//! Per sample, with the joint torques τ of inverse dynamics (distal form, no muscle forces),
//! the moment arms R (the chain's geometry, [`crate::dynamics::moment_arms`], or given) and the
//! joints chosen:
//!
//! $$\min_{F, r}\ \sum_m w_m\Big(\frac{F_m}{F_{\max,m}}\Big)^p + \sum_k \Big(\frac{r_k}{\rho_k}\Big)^2
//! \quad\text{s.t.}\quad \sum_m R_{km}F_m + r_k = \tau_k\ (k \in \text{joints}),\qquad
//! 0 \le F_m \le F_{\max,m},$$
//!
//! with reserve actuators r_k (optimal torques ρ_k) only when asked for.
//!
//! ## The solver
//!
//! The cost is separable and the bounds are a box, so the problem is solved through its dual,
//! a concave function of one multiplier per joint (J ≤ n of them, against M + J primal
//! variables): for multipliers λ, each variable minimises its own term of the Lagrangian,
//! $x_i(\lambda) = \arg\min_{l_i \le x \le u_i} c_i(x) - s_i x$ with $s = A^{\mathsf T}\lambda$, in
//! closed form (for p = 2, $x_i = \mathrm{clip}(s_i/h_i)$). The dual gradient is the
//! equality residual $b - A x(\lambda)$ and its (generalised) Hessian is $-A D A^{\mathsf T}$,
//! D the derivatives $dx_i/ds_i$ of the variables strictly inside their bounds. Newton's
//! method on the dual with a backtracking line search ([`solve`]) needs one J × J Cholesky
//! per iteration. For p = 2 the dual is piecewise quadratic and the method is an active-set
//! method: once the set of muscles at their bounds is the optimal one, one Newton step lands
//! on the optimum exactly (the equality residual is then rounding only); for other p > 1 it
//! converges superlinearly. A sample is optimal when the residual is within 1e-12 of the
//! largest term of A x, or within 1e-11 once a Newton step (or any step the line search
//! can take) no longer changes λ (x_i comes from s_i = (Aᵀλ)_i, a sum that can cancel, times
//! a curvature that can be large: that is the rounding floor). For the quadratic terms, a
//! residual over 1e-13 of the largest term is taken as the sign of an ill-conditioned
//! active set, and that set's exact solution (`polish`) replaces the iterate when it meets
//! the KKT conditions: found by the property tests, two muscles with the same moment arms
//! and curvatures of 1e6 had left 1.0e-9 N·m, where the exact solution leaves 8e-13. When
//! a full step overshoots, the quadratic terms make the dual piecewise quadratic along it and
//! the step length is its exact maximiser, found from the breakpoints; otherwise the step is
//! halved.
//!
//! Along a trajectory, for the quadratic terms, each sample first tries the previous sample's
//! active set: one J × J solve and one pass over A, accepted when x(λ) at its multipliers
//! meets the equalities (which proves it optimal, as x(λ) minimises the Lagrangian for every
//! λ); otherwise the Newton loop runs from the previous sample's multipliers. On the
//! benchmark's smooth trajectories 97–99 % of samples are settled by the prediction. The row
//! loops are specialised for J ≤ 9 (the compiler unrolls them).
//!
//! For p = 2 the prediction runs on four samples at once, one SIMD lane each (the project's
//! [`F`] lanes, compiled for AVX2 when the CPU has it): the four samples after a solved one
//! all try its active set, with the same operations in the same order as the one-sample
//! prediction, and each lane is accepted or refused by the same check. A refused lane (the
//! active set changed, a non-finite input, a failed factorisation) is solved on its own, from
//! the sample before it, in order, so every sample still starts from its predecessor. The
//! optimum is unique, so which path settles a sample changes its estimate by rounding only.
//! Groups start at each chunk's first sample, so the results do not depend on the thread
//! count. How many samples each path settled is in the result ([`Settled`]). Counted with callgrind on the benchmark's 3-joint × 9-muscle chain with
//! reserves, a sample took about 6,600 instructions with the first Newton solver, 4,470 with
//! the one-sample prediction and 2,290 with the four-sample one (inverse dynamics 330, the
//! moment arms 760, the prediction 700, writing the outputs 240, the samples solved on their
//! own about 150 spread over all); timed on one core it went from about 490 to about 300 ns
//! (AMD EPYC, 2 cores, same run).
//!
//! p = 1 (the sum of activations: a linear programme without reserves) has no curvature to follow.
//! It is solved by the proximal point method ([`solve_linear`]): each step is the problem with
//! Σ (F − y)² / (2η) added about the previous step's forces y (from y = 0, η = F_max² / (2w) first),
//! a quadratic problem of the kind above, with η growing tenfold per step; when a step reaches the
//! optimal active set, that set's KKT system (the free muscles' stationarity and the equalities) is
//! solved exactly and checked, or the duality gap of the linear problem closes. When several force
//! sets have the same cost (muscles with the same cost per unit of torque), the one returned is one
//! of them; on one joint whose muscles all cost the same, the first step's: the p = 2 optimum.
//!
//! A sample whose torques no tensions within the bounds can produce is "infeasible": the dual is
//! unbounded, and the iterates are tested for a certificate, a direction d with $d^{\mathsf T}\tau >
//! \max_{0 \le F \le F_{\max}} d^{\mathsf T}RF$ by more than 1e-9 of |dᵀτ| + Σ F_max |(Rᵀd)_m|. With
//! reserves every sample is feasible. A sample that neither converges nor is proved infeasible within
//! [`MAX_ITERATIONS`] (or [`PROXIMAL_STEPS`]) is "max_iterations": one infeasible by less than that margin,
//! or one asking exactly the most its muscles can give. Either way its forces are NaN, and the other samples are not affected.
//!
//! ## The linear algebra
//!
//! The per-sample systems are J × J with J ≤ n, 1 to 9 for the limbs this library is for.
//! They are factored by a hand-written Cholesky: the project's measurement of dense
//! factorisations per sample (see [`crate::dynamics`]) found faer's per-call cost several
//! times the whole factorisation at these sizes (143 ns at n = 3 against 26 ns). The p = 1
//! finish, a square system of at most 2J unknowns solved once per converged sample, uses
//! nalgebra's LU with full pivoting (its SVD solved these systems, of condition ~10⁶, to
//! about 1e-8 only).

// The solver's loops index rows and variables of small dense matrices, as the formulas do.
#![allow(clippy::needless_range_loop)]

use crate::dynamics::moment_arms_into;
use crate::error::{Error, Extent, Result};
use crate::inputs::{Inputs, Options, Parallelism};
use crate::inverse_dynamics::inverse_dynamics_into;
use crate::lanes::{Isa, Lane, F, LANES};
use crate::model::Chain;
use crate::outputs::{Buffers, Dims, Output, STATIC_OPTIMIZATION};

/// The status codes, in the order of their values in the `status` output.
pub const STATUS: [&str; 4] = ["optimal", "infeasible", "max_iterations", "non_finite_input"];

/// The solver's iteration limit per sample.
pub const MAX_ITERATIONS: usize = 100;

/// The outcome of one sample.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
#[repr(u8)]
pub enum Status {
    /// Solved: the KKT conditions hold.
    Optimal = 0,
    /// No tensions within the bounds produce the torques (and there are no reserves).
    Infeasible = 1,
    /// Neither solved nor proved infeasible within [`MAX_ITERATIONS`].
    MaxIterations = 2,
    /// An input of the sample (angle, velocity, acceleration, load, moment arm, bound) is NaN
    /// or infinite.
    NonFiniteInput = 3,
}

impl Status {
    /// Its name in [`STATUS`].
    pub fn name(self) -> &'static str {
        STATUS[self as usize]
    }
}

/// The muscles' upper bounds F_max.
#[derive(Debug, Clone, Copy, Default)]
pub enum MaxForces<'a> {
    /// The model's `max_force` of each muscle.
    #[default]
    Model,
    /// One per muscle (M values).
    PerMuscle(&'a [f64]),
    /// One per muscle and sample (N × M values, e.g. scaled by force–length–velocity).
    PerSample(&'a [f64]),
}

/// What static optimisation minimises, and over which joints.
#[derive(Debug, Clone, Copy)]
pub struct Settings<'a> {
    /// The exponent p (≥ 1) of the activation cost; 2 by default.
    pub exponent: f64,
    /// The weights w_m (M values, > 0); 1 by default.
    pub weights: Option<&'a [f64]>,
    /// The upper bounds.
    pub max_forces: MaxForces<'a>,
    /// Reserve actuators: one optimal torque ρ_k (> 0, N·m) per joint (n values); none by
    /// default.
    pub reserves: Option<&'a [f64]>,
    /// The moment arms R (N × n × M, as [`crate::dynamics::moment_arms`]); the chain's own by
    /// default.
    pub moment_arms: Option<&'a [f64]>,
    /// The joints whose torques the muscles must meet (1-based); all by default.
    pub joints: Option<&'a [usize]>,
    /// Threads over chunks of samples.
    pub parallelism: Parallelism,
}

impl Default for Settings<'_> {
    fn default() -> Self {
        Settings {
            exponent: 2.0,
            weights: None,
            max_forces: MaxForces::Model,
            reserves: None,
            moment_arms: None,
            joints: None,
            parallelism: Parallelism::default(),
        }
    }
}

/// The estimates of a batch, row-major over samples.
#[derive(Debug, Clone, PartialEq)]
pub struct StaticOptimization {
    /// Number of samples N.
    pub n_samples: usize,
    /// `N × M` tensions, N (NaN where the sample is not optimal).
    pub muscle_forces: Vec<f64>,
    /// `N × M` activations F / F_max.
    pub activation: Vec<f64>,
    /// `N × n` reserve torques, N·m.
    pub reserve_torque: Vec<f64>,
    /// `N × n` joint torques the muscles meet (inverse dynamics, distal form), N·m.
    pub joint_torque: Vec<f64>,
    /// `N` values of the cost at the estimate.
    pub objective: Vec<f64>,
    /// `N` iteration counts.
    pub iterations: Vec<f64>,
    /// `N` status codes (see [`STATUS`]).
    pub status: Vec<f64>,
    /// How many of the optimal samples each of the solver's paths settled.
    pub settled: Settled,
}

/// Samples per work item (and per batch of inverse dynamics and moment arms inside one).
const CHUNK: usize = 256;

/// The checked settings of a batch.
struct Problem<'a> {
    joints: Vec<usize>,
    weights: Vec<f64>,
    max_forces: MaxForces<'a>,
    model_max: Vec<f64>,
    reserves: Option<&'a [f64]>,
    moment_arms: Option<&'a [f64]>,
    exponent: f64,
}

/// Check the settings against the chain and the batch.
fn problem<'a>(chain: &Chain, big_n: usize, s: &Settings<'a>) -> Result<Problem<'a>> {
    let (n, m) = (chain.n_links(), chain.n_muscles());
    if !(s.exponent >= 1.0 && s.exponent.is_finite()) {
        return Err(Error::InvalidOption {
            argument: "exponent".into(),
            expected: "a finite number >= 1".into(),
            found: s.exponent.to_string(),
        });
    }
    let joints = crate::contributions::select_joints(chain, s.joints)?;
    if joints.is_empty() {
        return Err(Error::InvalidOption {
            argument: "joints".into(),
            expected: "at least one joint".into(),
            found: "none".into(),
        });
    }
    if let Some((i, &k)) = joints.iter().enumerate().find(|(i, k)| joints[..*i].contains(k)) {
        return Err(Error::InvalidOption {
            argument: "joints".into(),
            expected: "each joint once".into(),
            found: format!(
                "joint {k} twice (at positions {} and {i})",
                joints.iter().position(|&j| j == k).unwrap_or(0)
            ),
        });
    }
    let values = |argument: &str, v: &[f64], len: usize, layout: String| -> Result<()> {
        if v.len() != len {
            return Err(Error::shape(argument, Extent::Values(len), Extent::Values(v.len()), layout));
        }
        Ok(())
    };
    let positive = |argument: &str, v: &[f64], what: &dyn Fn(usize) -> String| -> Result<()> {
        match v.iter().position(|&x| !(x > 0.0 && x.is_finite())) {
            Some(i) => Err(Error::InvalidOption {
                argument: argument.into(),
                expected: "finite values > 0".into(),
                found: format!("{} at {}", v[i], what(i)),
            }),
            None => Ok(()),
        }
    };
    let muscle = |i: usize| format!("muscle {i} ({:?})", chain.muscle_names()[i]);
    let weights = match s.weights {
        Some(w) => {
            values("weights", w, m, format!("{m} muscles"))?;
            positive("weights", w, &muscle)?;
            w.to_vec()
        }
        None => vec![1.0; m],
    };
    if let Some(r) = s.reserves {
        values("reserves", r, n, format!("{n} joints"))?;
        positive("reserves", r, &|k| format!("joint {}", k + 1))?;
    }
    if let Some(r) = s.moment_arms {
        values("moment_arms", r, big_n * n * m, format!("{big_n} samples x {n} joints x {m} muscles"))?;
    }
    let mut model_max = vec![f64::NAN; m];
    match s.max_forces {
        MaxForces::Model => {
            for (i, mu) in chain.spec().muscles.iter().enumerate() {
                model_max[i] = mu.max_force.ok_or_else(|| Error::InvalidOption {
                    argument: "max_forces".into(),
                    expected:
                        "the muscles' maximum forces (give max_forces=, or max_force to every muscle of the model)"
                            .into(),
                    found: format!("none for {} ", muscle(i)),
                })?;
            }
        }
        MaxForces::PerMuscle(f) => {
            values("max_forces", f, m, format!("{m} muscles"))?;
            positive("max_forces", f, &muscle)?;
            model_max.copy_from_slice(f);
        }
        MaxForces::PerSample(f) => {
            values("max_forces", f, big_n * m, format!("{big_n} samples x {m} muscles"))?;
            // A non-finite bound makes its sample non-finite; a finite one must be > 0.
            if let Some(i) = f.iter().position(|&x| x.is_finite() && x <= 0.0) {
                return Err(Error::InvalidOption {
                    argument: "max_forces".into(),
                    expected: "values > 0".into(),
                    found: format!("{} at sample {}, {}", f[i], i / m, muscle(i % m)),
                });
            }
        }
    }
    if s.reserves.is_none() && s.moment_arms.is_none() {
        for &k in &joints {
            if !chain.muscles().iter().any(|mu| mu.spans(k)) {
                return Err(Error::UnactuatedJoint {
                    joint: k,
                    link: chain.body_name(k).unwrap_or_default().to_owned(),
                });
            }
        }
    }
    Ok(Problem {
        joints,
        weights,
        max_forces: s.max_forces,
        model_max,
        reserves: s.reserves,
        moment_arms: s.moment_arms,
        exponent: s.exponent,
    })
}

/// One sample's problem in the solver's form: J equality rows over V variables (the M
/// muscles, then one reserve per row when there are reserves).
pub struct Qp {
    /// Rows J and variables V.
    pub rows: usize,
    /// Variables: M muscles, then the reserves.
    pub vars: usize,
    /// Muscles M (the first M variables).
    pub muscles: usize,
    /// The constraint matrix by columns: variable i's J coefficients at `i * J..(i + 1) * J`.
    pub at: Vec<f64>,
    /// J right-hand sides (the joint torques).
    pub b: Vec<f64>,
    /// Per variable: the weight w (muscles; 1 for reserves).
    pub weight: Vec<f64>,
    /// Per variable: F_max of a muscle, ρ of a reserve.
    pub scale: Vec<f64>,
    /// The exponent p of the muscle terms (reserves are always squared).
    pub exponent: f64,
    /// Whether every term is the quadratic (x − o_i)² / (2 curv_i) (p = 2, with o = 0, and
    /// the proximal subproblems of p = 1), which the active-set shortcuts need.
    pub quadratic: bool,
    /// Per variable: the centre o_i of a quadratic term (0 but in the proximal subproblems).
    pub offset: Vec<f64>,
    /// Whether the centres are in use (the proximal subproblems of p = 1).
    pub prox: bool,
    /// Per variable: the curvature scale of [`Qp::curvatures`], kept with `scale`.
    pub curv: Vec<f64>,
    /// Per variable: the largest |coefficient| of its column, kept with `at`.
    pub colmax: Vec<f64>,
}

/// The solver's working vectors (allocated once per worker).
#[derive(Default)]
pub struct Work {
    s: Vec<f64>,
    x: Vec<f64>,
    d: Vec<f64>,
    g: Vec<f64>,
    k: Vec<f64>,
    step: Vec<f64>,
    trial: Vec<f64>,
    pre: Vec<f64>,
    gt: Vec<f64>,
    free: Vec<f64>,
    state: Vec<u8>,
    centre: Vec<f64>,
    events: Vec<(f64, f64)>,
    /// Whether `x` and `d` hold the optimum of the previous sample (its active set).
    known: bool,
    /// The path that settled the last optimal solve.
    path: Path,
}

impl Work {
    /// Sized for J rows and V variables (kept values stay).
    fn size(&mut self, j: usize, v: usize) {
        if self.x.len() != v || self.g.len() != j {
            for buf in [&mut self.s, &mut self.x, &mut self.d, &mut self.free] {
                buf.resize(v, 0.0);
            }
            for buf in [&mut self.g, &mut self.step, &mut self.trial, &mut self.pre, &mut self.gt] {
                buf.resize(j, 0.0);
            }
            self.k.resize(j * j, 0.0);
        }
    }

    /// Forget the previous sample's optimum: the next solve starts from its multipliers only.
    pub fn forget(&mut self) {
        self.known = false;
    }
}

/// The row count the solver's loops run over: the constant `J` of a specialised copy, or the
/// problem's own when `J` is 0. With a constant the compiler unrolls the short row loops,
/// which is most of the solver's time for the few joints of a limb.
#[inline(always)]
fn dim<const J: usize>(rows: usize) -> usize {
    if J == 0 {
        rows
    } else {
        J
    }
}

impl Qp {
    /// The minimiser of variable i's Lagrangian term c_i(x) − s x over its bounds, and its
    /// derivative in s (0 at a bound).
    #[inline]
    fn var<const PROX: bool>(&self, i: usize, s: f64, curv: f64) -> (f64, f64) {
        if i >= self.muscles {
            // (r / ρ)²: r = s ρ² / 2, unbounded.
            return (s * curv, curv);
        }
        let scale = self.scale[i];
        if self.quadratic {
            // (x − o)² / (2 curv) − s x: x = o + s · curv, clipped.
            let y = if PROX { self.offset[i] + s * curv } else { s * curv };
            // At the kink (y = 0) the muscle is about to leave its lower bound: its derivative
            // there is taken as the curvature, so that a cold start (λ = 0) moves.
            return if y <= 0.0 {
                (0.0, if y == 0.0 { curv } else { 0.0 })
            } else if y >= scale {
                (scale, 0.0)
            } else {
                (y, curv)
            };
        }
        if s <= 0.0 {
            return (0.0, if s == 0.0 { curv } else { 0.0 });
        }
        // w p x^{p−1} / F^p = s.
        let p = self.exponent;
        let x = scale * (s * scale / (self.weight[i] * p)).powf(1.0 / (p - 1.0));
        if x >= scale {
            (scale, 0.0)
        } else {
            // dx/ds = x / ((p − 1) s) grows without bound as s → 0 for p > 2: capped, so that a
            // muscle just leaving its lower bound does not freeze the Newton step.
            (x, (x / ((p - 1.0) * s)).min(1e3 * curv))
        }
    }

    /// Each variable's curvature scale into `curv`, from `scale` and `weight`: dx/ds of the
    /// p = 2 term with the same bound and weight (for p = 2 the slope of x(s) itself; for
    /// other p, for regularising and preconditioning the dual steps).
    pub fn curvatures(&mut self) {
        self.curv.resize(self.vars, 0.0);
        for i in 0..self.vars {
            let scale = self.scale[i];
            self.curv[i] = if i >= self.muscles { 0.5 * scale * scale } else { scale * scale / (2.0 * self.weight[i]) };
        }
    }

    /// Each column's largest |coefficient| into `colmax`, from `at`.
    pub fn column_sizes(&mut self) {
        let j = self.rows;
        self.colmax.resize(self.vars, 0.0);
        for (c, col) in self.colmax.iter_mut().zip(self.at.chunks_exact(j)) {
            *c = col.iter().fold(0.0f64, |m, x| m.max(x.abs()));
        }
    }

    /// Variable i's term of the objective at x: w (x / F_max)^p or (x / ρ)².
    #[inline]
    pub fn cost(&self, i: usize, x: f64) -> f64 {
        self.cost_at(i, x, self.scale[i])
    }

    /// [`Qp::cost`] with variable i's scale (F_max or ρ) given.
    #[inline]
    fn cost_at(&self, i: usize, x: f64, scale: f64) -> f64 {
        if i >= self.muscles {
            let r = x / scale;
            return r * r;
        }
        let a = x / scale;
        self.weight[i]
            * match self.exponent {
                2.0 => a * a,
                1.0 => a,
                p => a.powf(p),
            }
    }

    /// Variable i's term of the problem being solved: the objective's, or in a proximal
    /// subproblem its quadratic (up to a constant).
    #[inline]
    fn term(&self, i: usize, x: f64) -> f64 {
        if self.quadratic && self.exponent != 2.0 && i < self.muscles {
            let d = x - self.offset[i];
            return d * d / (2.0 * self.curv[i]);
        }
        self.cost(i, x)
    }

    /// x(λ) into `w.x` (and derivatives into `w.d`) and the residual b − A x(λ) into `w.gt`,
    /// in one pass over A; returns the dual value (when `VALUE`; 0 otherwise), the largest
    /// |residual| and the size of the terms of A x (for the tolerance).
    fn primal<const J: usize, const VALUE: bool>(&self, lambda: &[f64], w: &mut Work) -> (f64, f64, f64) {
        if self.prox {
            self.primal_pass::<J, VALUE, true>(lambda, w)
        } else {
            self.primal_pass::<J, VALUE, false>(lambda, w)
        }
    }

    /// [`Qp::primal`], with the centres o_i read only in the proximal subproblems (`PROX`).
    #[inline(always)]
    fn primal_pass<const J: usize, const VALUE: bool, const PROX: bool>(
        &self,
        lambda: &[f64],
        w: &mut Work,
    ) -> (f64, f64, f64) {
        let (j, v) = (dim::<J>(self.rows), self.vars);
        let lambda = &lambda[..j];
        let gt = &mut w.gt[..j];
        let b = &self.b[..j];
        let mut q = 0.0;
        let mut size = 0.0f64;
        for r in 0..j {
            q += lambda[r] * b[r];
            gt[r] = b[r];
            size = size.max(b[r].abs());
        }
        let (xs, ds, ss) = (&mut w.x[..v], &mut w.d[..v], &mut w.s[..v]);
        let (curv, colmax, offset) = (&self.curv[..v], &self.colmax[..v], &self.offset[..v]);
        for (i, col) in self.at[..j * v].chunks_exact(j).enumerate() {
            let col = &col[..j];
            let mut s = 0.0;
            for r in 0..j {
                s += col[r] * lambda[r];
            }
            let (x, d) = self.var::<PROX>(i, s, curv[i]);
            xs[i] = x;
            ds[i] = d;
            ss[i] = s;
            if VALUE {
                q += self.term(i, x) - s * x;
            }
            for r in 0..j {
                gt[r] -= col[r] * x;
            }
            // The largest |A_ri x_i| of the column, exactly, or of the centre o_i x_i was
            // computed from (nonzero in the proximal subproblems of p = 1 only): rounding in
            // o_i + curv_i s_i bounds the residual those can reach.
            size = size.max(if PROX { x.abs() + offset[i].abs() } else { x.abs() } * colmax[i]);
        }
        let res = gt.iter().fold(0.0f64, |m, x| m.max(x.abs()));
        (q, res, size)
    }

    /// Whether direction `d` (J values) certifies that no x within the bounds meets A x = b:
    /// dᵀb exceeds the largest dᵀA x over the box (only muscles are bounded).
    fn certifies_infeasible<const J: usize>(&self, d: &[f64]) -> bool {
        if self.vars > self.muscles {
            return false;
        }
        let (j, v) = (dim::<J>(self.rows), self.vars);
        let d = &d[..j];
        let norm = d.iter().map(|x| x * x).sum::<f64>().sqrt();
        if norm.is_nan() || norm <= 0.0 {
            return false;
        }
        let (mut db, mut size) = (0.0, 0.0);
        for r in 0..j {
            db += d[r] * self.b[r];
            size += (d[r] * self.b[r]).abs();
        }
        let mut support = 0.0;
        for (i, col) in self.at[..j * v].chunks_exact(j).enumerate() {
            let mut c = 0.0;
            for r in 0..j {
                c += col[r] * d[r];
            }
            support += self.scale[i] * c.max(0.0);
            size += self.scale[i] * c.abs();
        }
        db - support > 1e-9 * size
    }
}

/// The largest number of proximal steps for p = 1.
pub const PROXIMAL_STEPS: usize = 50;

/// Solve one sample with p = 1 from the multipliers `lambda` (a warm start), by the proximal
/// point method: each step solves the problem with the proximal term
/// Σ_m (F_m − y_m)² / (2 η_m) added about the previous step's forces y (from y = 0), a
/// quadratic problem of the kind [`solve`] solves exactly; η grows tenfold per step (up to
/// 10⁶ times the p = 2 curvature). The forces are optimal when the exact solution of the
/// active set a step reached passes the KKT conditions of the linear problem, or when the
/// duality gap of the linear problem closes (to 1e-10 of its terms). Returns the status and the solver iterations of
/// all the steps.
pub fn solve_linear(qp: &mut Qp, lambda: &mut [f64], w: &mut Work) -> (Status, usize) {
    let m = qp.muscles;
    w.centre.clear();
    w.centre.resize(m, 0.0);
    let (mut theta, mut total) = (1.0, 0);
    for _ in 0..PROXIMAL_STEPS {
        for i in 0..m {
            let (f, wt) = (qp.scale[i], qp.weight[i]);
            let eta = theta * f * f / (2.0 * wt);
            qp.curv[i] = eta;
            // c x + (x − y)² / (2 η) = (x − (y − η c))² / (2 η) + const, c = w / F_max.
            qp.offset[i] = w.centre[i] - eta * wt / f;
        }
        let (status, iterations) = solve(qp, lambda, w);
        total += iterations;
        if status != Status::Optimal {
            return (status, total);
        }
        if qp.finish_linear(lambda, w) {
            w.path = Path::LinearActiveSet;
            return (Status::Optimal, total);
        }
        if qp.gap_closed(lambda, w) {
            w.path = Path::DualityGap;
            return (Status::Optimal, total);
        }
        w.centre.copy_from_slice(&w.x[..m]);
        theta = (theta * 10.0).min(1e6);
    }
    (Status::MaxIterations, total)
}

impl Qp {
    /// For p = 1: the exact optimum of the active set the proximal step reached, if it is
    /// one: muscles at a bound stay there; the free muscles' stationarity (Aᵀλ)_m = w_m /
    /// F_max,m and the equalities A_F F_F + D λ = b − A_U F_U (D = diag(ρ²/2) of the
    /// reserves) solved together (a small square system);
    /// kept, in `w.x` and λ, when the free forces are within their bounds, the bound muscles'
    /// multipliers have the right sign and the equalities hold to rounding: the KKT
    /// conditions of the linear problem, which prove it optimal.
    fn finish_linear(&self, lambda: &mut [f64], w: &mut Work) -> bool {
        let (j, v, m) = (self.rows, self.vars, self.muscles);
        let col = |i: usize| &self.at[i * j..(i + 1) * j];
        // The free muscles with linearly independent columns are solved for; one whose column
        // depends on theirs (a tie: equal cost per unit of torque) is held at its force,
        // which any point of the tied face may have, and only its stationarity checked.
        let mut basis: Vec<Vec<f64>> = Vec::new();
        let mut free = Vec::new();
        let mut held = Vec::new();
        for i in (0..m).filter(|&i| w.x[i] > 0.0 && w.x[i] < self.scale[i]) {
            let mut r = col(i).to_vec();
            for q in &basis {
                let d: f64 = r.iter().zip(q).map(|(a, b)| a * b).sum();
                r.iter_mut().zip(q).for_each(|(a, b)| *a -= d * b);
            }
            let norm = r.iter().map(|x| x * x).sum::<f64>().sqrt();
            let size = col(i).iter().map(|x| x * x).sum::<f64>().sqrt();
            if norm > 1e-9 * size {
                r.iter_mut().for_each(|x| *x /= norm);
                basis.push(r);
                free.push(i);
            } else {
                held.push(i);
            }
        }
        let nf = free.len();
        let mut sys = nalgebra::DMatrix::<f64>::zeros(j + nf, nf + j);
        let mut rhs = nalgebra::DVector::<f64>::zeros(j + nf);
        for r in 0..j {
            rhs[r] = self.b[r];
        }
        for i in 0..m {
            let fixed = if w.x[i] >= self.scale[i] || held.contains(&i) { w.x[i] } else { 0.0 };
            if fixed != 0.0 {
                for r in 0..j {
                    rhs[r] -= col(i)[r] * fixed;
                }
            }
        }
        for (c, &i) in free.iter().enumerate() {
            for r in 0..j {
                sys[(r, c)] = col(i)[r];
                sys[(j + c, nf + r)] = col(i)[r];
            }
            rhs[j + c] = self.weight[i] / self.scale[i];
        }
        for k in m..v {
            // Reserve k − m is the unit column of row k − m: r = ρ² λ / 2.
            let r = k - m;
            sys[(r, nf + r)] = 0.5 * self.scale[k] * self.scale[k];
        }
        // LU with full pivoting: nalgebra's SVD solves such systems (condition ~10⁶) to about
        // 1e-8 only. Singular (a degenerate vertex) is left to the gap test.
        let Some(z) = sys.clone().full_piv_lu().solve(&rhs) else { return false };
        if !z.iter().all(|x| x.is_finite()) {
            return false;
        }
        // The free muscles' stationarity must hold to the rounding of its terms (an
        // ill-conditioned system can be solved inaccurately).
        let stationarity = &sys * &z - &rhs;
        for (c, &i) in free.iter().enumerate() {
            let terms: f64 = (0..j).map(|r| (col(i)[r] * z[nf + r]).abs()).sum();
            if stationarity[j + c].abs() > 1e-10 * (rhs[j + c] + terms) {
                return false;
            }
        }
        let tol = 1e-9;
        let mut x = w.x[..v].to_vec();
        for (c, &i) in free.iter().enumerate() {
            let f = self.scale[i];
            if !(z[c] >= -tol * f && z[c] <= f * (1.0 + tol)) {
                return false;
            }
            x[i] = z[c].clamp(0.0, f);
        }
        let l = z.rows(nf, j);
        for k in m..v {
            x[k] = 0.5 * self.scale[k] * self.scale[k] * l[k - m];
        }
        // The bound muscles' multipliers: s ≤ c at 0, s ≥ c at F_max; a held one's s = c.
        for i in 0..m {
            if free.contains(&i) {
                continue;
            }
            let s: f64 = (0..j).map(|r| col(i)[r] * l[r]).sum();
            let c = self.weight[i] / self.scale[i];
            let ok = if held.contains(&i) {
                (s - c).abs() <= tol * c
            } else if x[i] <= 0.0 {
                s <= c * (1.0 + tol)
            } else {
                s >= c * (1.0 - tol)
            };
            if !ok {
                return false;
            }
        }
        // The equalities, to rounding.
        let mut size = self.b[..j].iter().fold(0.0f64, |a, b| a.max(b.abs()));
        let mut res = self.b[..j].to_vec();
        for i in 0..v {
            for r in 0..j {
                res[r] -= col(i)[r] * x[i];
            }
            size = size.max(x[i].abs() * self.colmax[i]);
        }
        if res.iter().any(|g| g.abs() > 1e-12 * size) {
            return false;
        }
        w.x[..v].copy_from_slice(&x);
        for r in 0..j {
            lambda[r] = l[r];
        }
        true
    }

    /// For p = 1: whether x (`w.x`, within the bounds) and the multipliers λ close the
    /// duality gap of the linear problem,
    /// Σ w F / F_max + Σ (r / ρ)² − [λᵀb − Σ_m F_max,m max(0, s_m − w_m / F_max,m)
    /// − Σ_k ρ_k² s_k² / 4] with s = Aᵀλ, to 1e-10 of the size of its terms (Σ_r |λ_r b_r|
    /// plus, per variable, its cost, its term of the dual and |s_i x_i|), with x meeting the
    /// equalities to 1e-12 of their largest term (|b_r| and |x_i| max_r |a_ri|).
    fn gap_closed(&self, lambda: &[f64], w: &Work) -> bool {
        let (j, v, m) = (self.rows, self.vars, self.muscles);
        let mut primal = 0.0;
        let (mut dual, mut size) = (0.0, 0.0);
        for r in 0..j {
            dual += lambda[r] * self.b[r];
            size += (lambda[r] * self.b[r]).abs();
        }
        for (i, col) in self.at[..j * v].chunks_exact(j).enumerate() {
            let s: f64 = col.iter().zip(lambda).map(|(a, l)| a * l).sum();
            let x = w.x[i];
            let term = self.cost(i, x);
            primal += term;
            let conj = if i < m {
                self.scale[i] * (s - self.weight[i] / self.scale[i]).max(0.0)
            } else {
                0.25 * self.scale[i] * self.scale[i] * s * s
            };
            dual -= conj;
            size += term.abs() + conj + (s * x).abs();
        }
        // The subproblems meet the equalities only to the rounding of their centres: the
        // forces must meet them as tightly as any other estimate.
        let mut scale = self.b[..j].iter().fold(0.0f64, |a, b| a.max(b.abs()));
        let mut res = self.b[..j].to_vec();
        for (i, col) in self.at[..j * v].chunks_exact(j).enumerate() {
            for r in 0..j {
                res[r] -= col[r] * w.x[i];
            }
            scale = scale.max(w.x[i].abs() * self.colmax[i]);
        }
        res.iter().all(|g| g.abs() <= 1e-12 * scale) && primal - dual <= 1e-10 * size
    }
}

/// Solve one sample from the multipliers `lambda` (J values, a warm start; the solution's on
/// return). Returns the status and the iteration count; the solution is in `w.x`.
pub fn solve(qp: &Qp, lambda: &mut [f64], w: &mut Work) -> (Status, usize) {
    macro_rules! by_rows {
        ($($j:literal)*) => {
            match qp.rows {
                $($j => solve_rows::<$j>(qp, lambda, w),)*
                _ => solve_rows::<0>(qp, lambda, w),
            }
        };
    }
    by_rows!(1 2 3 4 5 6 7 8 9)
}

fn solve_rows<const J: usize>(qp: &Qp, lambda: &mut [f64], w: &mut Work) -> (Status, usize) {
    let (j, v) = (dim::<J>(qp.rows), qp.vars);
    w.size(j, v);
    if qp.quadratic && std::mem::take(&mut w.known) && predict::<J>(qp, lambda, w) {
        (w.known, w.path) = (true, Path::Prediction);
        return (Status::Optimal, 1);
    }
    w.path = Path::Newton;
    let start = qp.primal::<J, true>(lambda, w);
    std::mem::swap(&mut w.g, &mut w.gt);
    let status = newton::<J>(qp, lambda, w, start);
    w.known = status.0 == Status::Optimal;
    status
}

/// For p = 2, along a trajectory: the optimum of the previous sample's active set (its
/// muscles at a bound stay at that bound, the others and the reserves solve the equalities
/// in closed form, as in [`polish`]), accepted when x(λ) at its multipliers meets the
/// equalities, which proves it optimal (x(λ) minimises the Lagrangian for any λ). One J × J
/// solve and one pass over A, against the Newton loop's two passes. On refusal `lambda` is
/// unchanged.
fn predict<const J: usize>(qp: &Qp, lambda: &mut [f64], w: &mut Work) -> bool {
    let (j, v, m) = (dim::<J>(qp.rows), qp.vars, qp.muscles);
    w.step[..j].copy_from_slice(&qp.b[..j]);
    let k = &mut w.k[..j * j];
    k.fill(0.0);
    for (i, col) in qp.at[..j * v].chunks_exact(j).enumerate() {
        match standing(i, m, w.x[i], w.d[i]) {
            FREE => {
                rank_one::<J>(k, col, qp.curv[i]);
                if i < m && qp.offset[i] != 0.0 {
                    for r in 0..j {
                        w.step[r] -= col[r] * qp.offset[i];
                    }
                }
            }
            AT_UPPER => {
                // At its upper bound (this sample's).
                for r in 0..j {
                    w.step[r] -= col[r] * qp.scale[i];
                }
            }
            _ => {}
        }
    }
    // Not regularised: a singular K fails the factorisation, an ill-conditioned one the
    // check below, and either way the Newton loop takes over.
    if cholesky::<J, f64>(k, j) != 1.0 {
        return false;
    }
    cholesky_solve::<J, f64>(&w.k, j, &mut w.step);
    let candidate = std::mem::take(&mut w.step);
    let (_, res, size) = qp.primal::<J, false>(&candidate, w);
    let ok = res <= 1e-12 * size;
    if ok {
        lambda[..j].copy_from_slice(&candidate[..j]);
        std::mem::swap(&mut w.g, &mut w.gt);
    }
    w.step = candidate;
    ok
}

/// Newton's method on the dual from `lambda`, with x(λ), the residual `w.g` and the dual
/// value `q` already evaluated there.
fn newton<const J: usize>(
    qp: &Qp,
    lambda: &mut [f64],
    w: &mut Work,
    (mut q, mut res, mut size): (f64, f64, f64),
) -> (Status, usize) {
    let (j, v) = (dim::<J>(qp.rows), qp.vars);
    // The diagonal of A C Aᵀ with every variable free.
    w.pre[..j].fill(0.0);
    for (i, col) in qp.at[..j * v].chunks_exact(j).enumerate() {
        for r in 0..j {
            w.pre[r] += col[r] * col[r] * qp.curv[i];
        }
    }
    for r in 0..j {
        w.pre[r] = w.pre[r].max(1e-300);
    }
    for it in 0..=MAX_ITERATIONS {
        if res <= 1e-12 * size {
            // Well above the rounding of A x (an ill-conditioned active set, whose large
            // curvatures magnify the rounding of λ): the exact solution of the active set
            // usually is not.
            if qp.quadratic && res > 1e-13 * size && polish::<J>(qp, lambda, w) {
                return (Status::Optimal, it + 1);
            }
            return (Status::Optimal, it);
        }
        if it == MAX_ITERATIONS {
            break;
        }
        if qp.certifies_infeasible::<J>(lambda) || qp.certifies_infeasible::<J>(&w.g) {
            return (Status::Infeasible, it);
        }
        // K = A D Aᵀ (lower triangle), regularised (relative to the same product with every
        // variable free) where the free variables do not span the rows.
        let k = &mut w.k[..j * j];
        k.fill(0.0);
        for (i, col) in qp.at[..j * v].chunks_exact(j).enumerate() {
            let di = w.d[i];
            if di == 0.0 {
                continue;
            }
            rank_one::<J>(k, col, di);
        }
        for r in 0..j {
            k[r * j + r] += 1e-12 * w.pre[r];
        }
        let newton = cholesky::<J, f64>(k, j) == 1.0;
        if newton {
            w.step[..j].copy_from_slice(&w.g[..j]);
            cholesky_solve::<J, f64>(&w.k, j, &mut w.step);
            // At the precision of the multipliers: the Newton step no longer changes λ, and x(λ)
            // cannot get closer (x_i is computed from s_i = (Aᵀλ)_i, a sum that can cancel,
            // times a curvature that can be large). Converged if the residual is small.
            let lmax = lambda[..j].iter().fold(0.0f64, |a, b| a.max(b.abs()));
            let smax = w.step[..j].iter().fold(0.0f64, |a, b| a.max(b.abs()));
            if smax <= 4.0 * f64::EPSILON * lmax && res <= 1e-11 * size {
                return (Status::Optimal, it);
            }
        }
        let before = res;
        let mut accepted = newton && line_search::<J>(qp, lambda, w, &mut q, &mut res, &mut size);
        if accepted && res > 0.5 * before && before <= 1e-6 * size && qp.quadratic && polish::<J>(qp, lambda, w) {
            // Stalled at a degenerate optimum (a muscle at its bound with a zero multiplier):
            // the exact solution of the active set, checked against the KKT conditions.
            return (Status::Optimal, it + 1);
        }
        if !accepted {
            // Steepest ascent, preconditioned by the all-free curvature.
            for r in 0..j {
                w.step[r] = w.g[r] / w.pre[r];
            }
            accepted = line_search::<J>(qp, lambda, w, &mut q, &mut res, &mut size);
        }
        if !accepted {
            // No ascent left at the precision of the dual. For the quadratic terms the exact
            // optimum of the active set may still be found; failing that, with the residual
            // at its rounding floor (as above: an ill-conditioned set, whose large curvatures
            // magnify the rounding of s_i, can keep it just over 1e-12 of the largest term),
            // λ is optimal.
            if qp.quadratic && res <= 1e-6 * size && polish::<J>(qp, lambda, w) {
                return (Status::Optimal, it + 1);
            }
            if res <= 1e-11 * size {
                return (Status::Optimal, it + 1);
            }
            let infeasible = qp.certifies_infeasible::<J>(&w.g);
            return (if infeasible { Status::Infeasible } else { Status::MaxIterations }, it + 1);
        }
    }
    (Status::MaxIterations, MAX_ITERATIONS)
}

/// For the quadratic terms: the exact optimum of the active set of `w.x` (each variable at a
/// bound stays there, the others solve the equalities in closed form, x_F = o_F + C_F A_Fᵀ λ
/// with (A_F C_F A_Fᵀ) λ = b − A_fixed x_fixed − A_F o_F), written to `w.x` and λ if it
/// satisfies the KKT conditions: the free variables within their bounds, and each bound
/// variable's multiplier of the right sign (to 1e-9). A free variable that lands beyond a
/// bound by no more than that is fixed at the bound and the set solved again (a degenerate
/// optimum: at the bound with a zero multiplier), at most three times. Returns whether it
/// succeeded.
fn polish<const J: usize>(qp: &Qp, lambda: &mut [f64], w: &mut Work) -> bool {
    let (j, v, m) = (dim::<J>(qp.rows), qp.vars, qp.muscles);
    let tol = 1e-9;
    // 0: at 0, 1: free, 2: at F_max.
    w.state.clear();
    w.state.extend((0..v).map(|i| {
        let x = w.x[i];
        if i >= m || (x > 0.0 && x < qp.scale[i]) {
            1
        } else if x <= 0.0 {
            0
        } else {
            2
        }
    }));
    let mut settled = false;
    for _round in 0..3 {
        // The right-hand side of the free variables, and their matrix (lower triangle).
        w.step[..j].copy_from_slice(&qp.b[..j]);
        let k = &mut w.k[..j * j];
        k.fill(0.0);
        for (i, col) in qp.at[..j * v].chunks_exact(j).enumerate() {
            let fixed = match w.state[i] {
                1 => {
                    rank_one::<J>(k, col, qp.curv[i]);
                    // A free variable is o_i + curv_i s_i: its centre moves to the right.
                    if i < m {
                        qp.offset[i]
                    } else {
                        0.0
                    }
                }
                0 => 0.0,
                _ => qp.scale[i],
            };
            if fixed != 0.0 {
                for r in 0..j {
                    w.step[r] -= col[r] * fixed;
                }
            }
        }
        if cholesky::<J, f64>(k, j) != 1.0 {
            return false;
        }
        cholesky_solve::<J, f64>(&w.k, j, &mut w.step);
        let mut moved = false;
        for (i, col) in qp.at[..j * v].chunks_exact(j).enumerate() {
            let s: f64 = (0..j).map(|r| col[r] * w.step[r]).sum();
            let y = if i < m { qp.offset[i] } else { 0.0 } + s * qp.curv[i];
            if i >= m {
                w.free[i] = y;
                continue;
            }
            let f = qp.scale[i];
            w.free[i] = match w.state[i] {
                1 if y < 0.0 || y > f => {
                    // Beyond a bound: within the tolerance it is that bound, otherwise the
                    // active set is not the optimal one.
                    if y < -tol * f || y > f * (1.0 + tol) {
                        return false;
                    }
                    w.state[i] = if y < 0.0 { 0 } else { 2 };
                    moved = true;
                    y.clamp(0.0, f)
                }
                1 => y,
                // The unclipped minimiser beyond the bound: at 0, o + curv s ≤ 0; at F_max,
                // o + curv s ≥ F_max.
                0 if y > tol * f => return false,
                0 => 0.0,
                _ if y < f * (1.0 - tol) => return false,
                _ => f,
            };
        }
        if !moved {
            settled = true;
            break;
        }
    }
    if !settled {
        return false;
    }
    // The equalities must hold at these forces (an ill-conditioned set can leave them off by
    // more than rounding).
    let mut size = qp.b[..j].iter().fold(0.0f64, |m, x| m.max(x.abs()));
    w.gt[..j].copy_from_slice(&qp.b[..j]);
    for (i, col) in qp.at[..j * v].chunks_exact(j).enumerate() {
        let x = w.free[i];
        for r in 0..j {
            w.gt[r] -= col[r] * x;
        }
        size = size.max((x.abs() + qp.offset[i].abs()) * qp.colmax[i]);
    }
    if w.gt[..j].iter().any(|g| g.abs() > 1e-12 * size) {
        return false;
    }
    w.x[..v].copy_from_slice(&w.free[..v]);
    lambda[..j].copy_from_slice(&w.step[..j]);
    w.path = Path::ExactActiveSet;
    true
}

/// Backtracking along `w.step` on the (concave) dual: accept the first t with sufficient
/// ascent, updating λ, x(λ), the residual `w.g` and the dual value `q`; false (with `w.x`
/// that of λ again) if none is found.
fn line_search<const J: usize>(
    qp: &Qp,
    lambda: &mut [f64],
    w: &mut Work,
    q: &mut f64,
    res: &mut f64,
    size: &mut f64,
) -> bool {
    let j = dim::<J>(qp.rows);
    let slope: f64 = (0..j).map(|r| w.g[r] * w.step[r]).sum();
    if slope.is_nan() || slope <= 0.0 {
        return false;
    }
    let mut t = 1.0;
    for attempt in 0..60 {
        for r in 0..j {
            w.trial[r] = lambda[r] + t * w.step[r];
        }
        let trial = std::mem::take(&mut w.trial);
        let (qt, rt, st) = qp.primal::<J, true>(&trial, w);
        w.trial = trial;
        // The full step is also taken when it shrinks the residual (the dual's gradient)
        // without lowering the dual beyond its rounding: near the optimum the dual's values
        // differ by less than their rounding, and only the residual still tells a better
        // point from a worse one.
        let shrinks = attempt == 0 && qt >= *q - 64.0 * f64::EPSILON * q.abs().max(qt.abs()) && rt <= 0.5 * *res;
        // A step too short to change λ in floating point is no step: accepting it would
        // repeat the same iteration until the limit.
        let moved = w.trial[..j] != lambda[..j];
        if moved && (shrinks || qt >= *q + 1e-4 * t * slope) {
            lambda[..j].copy_from_slice(&w.trial[..j]);
            std::mem::swap(&mut w.g, &mut w.gt);
            (*q, *res, *size) = (qt, rt, st);
            return true;
        }
        t = if attempt == 0 && qp.quadratic {
            // The full step overshoots: for quadratic terms the dual along the step is
            // piecewise quadratic, and its maximiser is found exactly from the breakpoints
            // (halving from 1 could only creep towards a kink far below it).
            let best = exact_step::<J>(qp, lambda, w);
            if best > 0.0 && best < 1.0 {
                best
            } else {
                0.5
            }
        } else {
            t * 0.5
        };
    }
    // x(λ) must stay that of λ.
    qp.primal::<J, true>(lambda, w);
    false
}

/// For quadratic terms: the t ≥ 0 that maximises the dual along λ + t · step. Each variable
/// is x_i(t) = clip(o_i + curv_i (s_i + t σ_i)), σ = Aᵀ step, linear between at most two
/// breakpoints, so the dual's derivative stepᵀ(b − A x(t)) is piecewise linear and
/// decreasing: swept over the sorted breakpoints to its zero. Returns 0 if there is no
/// ascent along the step.
fn exact_step<const J: usize>(qp: &Qp, lambda: &[f64], w: &mut Work) -> f64 {
    let (j, v, m) = (dim::<J>(qp.rows), qp.vars, qp.muscles);
    let step = &w.step[..j];
    // q'(t) = Σ_r step_r b_r − Σ_i σ_i x_i(t); at t: slope and its rate.
    let mut d0: f64 = (0..j).map(|r| step[r] * qp.b[r]).sum();
    let mut rate = 0.0;
    let mut events: Vec<(f64, f64)> = std::mem::take(&mut w.events);
    events.clear();
    for (i, col) in qp.at[..j * v].chunks_exact(j).enumerate() {
        let (mut si, mut sigma) = (0.0, 0.0);
        for r in 0..j {
            si += col[r] * lambda[r];
            sigma += col[r] * step[r];
        }
        let c = qp.curv[i];
        let y = if i < m { qp.offset[i] } else { 0.0 } + c * si;
        let dy = c * sigma;
        if i >= m {
            d0 -= sigma * y;
            rate += sigma * dy;
            continue;
        }
        let f = qp.scale[i];
        let x0 = y.clamp(0.0, f);
        d0 -= sigma * x0;
        // Where y(t) crosses 0 and F (t > 0): entering or leaving the linear part.
        // Inside, or on a bound and moving in (the cold start λ = 0 puts every muscle at y = 0).
        let inside = (y > 0.0 && y < f) || (y == 0.0 && dy > 0.0) || (y == f && dy < 0.0);
        if inside {
            rate += sigma * dy;
        }
        if dy != 0.0 {
            for bound in [0.0, f] {
                let t = (bound - y) / dy;
                if t > 0.0 {
                    // Entering (the variable was outside on the side of this bound) or leaving.
                    let entering = if bound == 0.0 { y <= 0.0 } else { y >= f };
                    events.push((t, if entering { sigma * dy } else { -sigma * dy }));
                }
            }
        }
    }
    events.sort_by(|a, b| a.0.total_cmp(&b.0));
    let mut t = 0.0;
    let mut best = 0.0;
    if d0 > 0.0 {
        best = f64::INFINITY;
        for &(te, drate) in &events {
            // On [t, te]: q'(τ) = d0 − rate (τ − t).
            if rate > 0.0 && t + d0 / rate <= te {
                best = t + d0 / rate;
                break;
            }
            d0 -= rate * (te - t);
            t = te;
            rate += drate;
        }
        if best.is_infinite() && rate > 0.0 {
            best = t + d0 / rate;
        }
    }
    w.events = events;
    best
}

/// K += c · col colᵀ on the lower triangle of K (J × J, row-major), the only part read.
#[inline(always)]
fn rank_one<const J: usize>(k: &mut [f64], col: &[f64], c: f64) {
    let j = dim::<J>(col.len());
    for r1 in 0..j {
        let c = col[r1] * c;
        for r2 in 0..=r1 {
            k[r1 * j + r2] += c * col[r2];
        }
    }
}

/// In-place Cholesky of a small SPD matrix (row-major, lower triangle read and written), in
/// every lane; returns 1 in a lane whose pivots were all positive, 0 in one whose matrix is
/// not positive definite (its factor is then not to be used).
#[inline(always)]
fn cholesky<const J: usize, L: Lane>(a: &mut [L], n: usize) -> L {
    let n = dim::<J>(n);
    let mut ok = L::splat(1.0);
    for k in 0..n {
        let mut s = a[k * n + k];
        for p in 0..k {
            s -= a[k * n + p] * a[k * n + p];
        }
        // NaN compares false: a NaN pivot fails too.
        ok = L::from_fn(|l| if ok.get(l) == 1.0 && s.get(l) > 0.0 { 1.0 } else { 0.0 });
        let l = s.sqrt();
        a[k * n + k] = l;
        for i in k + 1..n {
            let mut x = a[i * n + k];
            for p in 0..k {
                x -= a[i * n + p] * a[k * n + p];
            }
            a[i * n + k] = x / l;
        }
    }
    ok
}

/// Solve L Lᵀ x = b in place with the factor of [`cholesky`] (the mass matrix's solve, with
/// the row count a constant in the specialised copies).
#[inline(always)]
fn cholesky_solve<const J: usize, L: Lane>(a: &[L], n: usize, b: &mut [L]) {
    crate::stages::mass_matrix::cholesky_solve(a, dim::<J>(n), b);
}

/// The active set's codes: a variable at its lower bound, free (every reserve is), or at its
/// upper bound.
const AT_LOWER: u8 = 0;
const FREE: u8 = 1;
const AT_UPPER: u8 = 2;

/// Where variable i (of `muscles` muscles, then the reserves) of a solution stands, from its
/// value x and its derivative d = dx/ds: free where d ≠ 0, else at the bound x is at. The
/// prediction's one reading of an active set.
#[inline(always)]
fn standing(i: usize, muscles: usize, x: f64, d: f64) -> u8 {
    if i >= muscles || d != 0.0 {
        FREE
    } else if x > 0.0 {
        AT_UPPER
    } else {
        AT_LOWER
    }
}

/// The active set of the solution in `w` ([`standing`] of each variable).
fn active_set(qp: &Qp, w: &Work, state: &mut Vec<u8>) {
    state.clear();
    state.extend((0..qp.vars).map(|i| standing(i, qp.muscles, w.x[i], w.d[i])));
}

/// The working arrays of [`predict_lanes`]: one lane per sample of a group of [`LANES`].
#[derive(Default)]
struct LaneWork {
    /// J × M coefficients, row by row (the reserves' columns are unit vectors).
    at: Vec<F>,
    /// The n joint torques.
    tau: Vec<F>,
    /// J right-hand sides.
    b: Vec<F>,
    /// Per variable: F_max (a muscle's, per sample when the bounds are), ρ (a reserve's).
    scale: Vec<F>,
    /// Per variable: the curvature of [`Qp::curvatures`].
    curv: Vec<F>,
    /// Per muscle: the largest |coefficient| of its column.
    colmax: Vec<F>,
    /// J × J: the active set's matrix, then its Cholesky factor.
    k: Vec<F>,
    /// J multipliers.
    lambda: Vec<F>,
    /// Per variable: x(λ) and its derivative (as [`Qp::primal`] leaves them in `Work`).
    x: Vec<F>,
    d: Vec<F>,
    /// `lambda`, `x` and `d` of the group before (see [`LaneWork::keep`]).
    kept: [Vec<F>; 3],
    /// J residuals.
    gt: Vec<F>,
    /// The active set of the sample before the group ([`active_set`]).
    state: Vec<u8>,
    /// One lane's variables and scales, for [`write_sample`].
    xs: Vec<f64>,
    ss: Vec<f64>,
}

impl LaneWork {
    /// Sized for `qp` and n links, with its scales and curvatures (those of the muscles are set per group
    /// when the bounds are given per sample).
    fn new(qp: &Qp, n: usize) -> LaneWork {
        let (j, v, m) = (qp.rows, qp.vars, qp.muscles);
        LaneWork {
            at: vec![F::zero(); j * m],
            tau: vec![F::zero(); n],
            b: vec![F::zero(); j],
            scale: qp.scale.iter().map(|&x| F::splat(x)).collect(),
            curv: qp.curv.iter().map(|&x| F::splat(x)).collect(),
            colmax: vec![F::zero(); m],
            k: vec![F::zero(); j * j],
            lambda: vec![F::zero(); j],
            x: vec![F::zero(); v],
            d: vec![F::zero(); v],
            kept: [vec![F::zero(); j], vec![F::zero(); v], vec![F::zero(); v]],
            gt: vec![F::zero(); j],
            state: Vec::with_capacity(v),
            xs: vec![0.0; v],
            ss: vec![0.0; v],
        }
    }

    /// The solutions of this group kept, before the next group's candidates are written: a
    /// lane `q` of the kept group is lane `q + LANES` to [`LaneWork::restore`] and
    /// [`LaneWork::active_set`].
    fn keep(&mut self) {
        std::mem::swap(&mut self.kept[0], &mut self.lambda);
        std::mem::swap(&mut self.kept[1], &mut self.x);
        std::mem::swap(&mut self.kept[2], &mut self.d);
    }

    /// λ, x and d of lane `q` (of the kept group from `LANES` on).
    fn lane(&self, q: usize) -> (&[F], &[F], &[F], usize) {
        if q < LANES {
            (&self.lambda, &self.x, &self.d, q)
        } else {
            (&self.kept[0], &self.kept[1], &self.kept[2], q - LANES)
        }
    }

    /// Lane `q`'s solution as the previous sample's optimum of `w` and `lambda`, from which
    /// the next sample starts.
    fn restore(&self, q: usize, w: &mut Work, lambda: &mut [f64]) {
        let (l, x, d, q) = self.lane(q);
        let (j, v) = (l.len(), x.len());
        w.size(j, v);
        for i in 0..v {
            w.x[i] = x[i].0[q];
            w.d[i] = d[i].0[q];
        }
        for r in 0..j {
            lambda[r] = l[r].0[q];
        }
        w.known = true;
    }

    /// The active set of lane `q`'s solution into `state` ([`standing`] of each variable).
    fn active_set(&mut self, q: usize) {
        let m = self.colmax.len();
        let mut state = std::mem::take(&mut self.state);
        let (_, x, d, q) = self.lane(q);
        state.clear();
        state.extend(x.iter().zip(d).enumerate().map(|(i, (x, d))| standing(i, m, x.0[q], d.0[q])));
        self.state = state;
    }

    /// Lane `q`'s variables and scales into `xs` and `ss`.
    fn extract(&mut self, q: usize) {
        for i in 0..self.x.len() {
            self.xs[i] = self.x[i].0[q];
            self.ss[i] = self.scale[i].0[q];
        }
    }
}

/// The inputs of one group of [`LANES`] consecutive samples.
struct Group<'a> {
    /// Their joint torques, `LANES × n`.
    tau: &'a [f64],
    /// Their moment arms, `LANES × n × M`.
    arms: &'a [f64],
    /// Their bounds, `LANES × M`, when given per sample.
    bounds: Option<&'a [f64]>,
    /// Links n.
    n: usize,
}

#[inline(always)]
fn lanewise(a: F, f: impl Fn(f64) -> f64) -> F {
    F(std::array::from_fn(|l| f(a.0[l])))
}

#[inline(always)]
fn lane_max(a: F, b: F) -> F {
    F(std::array::from_fn(|l| a.0[l].max(b.0[l])))
}
/// For p = 2, along a trajectory: [`predict`] for [`LANES`] consecutive samples at once, one
/// SIMD lane each, all from the active set of the sample before them (`ln.state`), with the
/// same operations in the same order as [`predict`] and [`Qp::primal`]. Returns which lanes
/// it proved optimal — x(λ) at the multipliers of the set meets the equalities — with their
/// solutions in `ln.x`, `ln.d` and `ln.lambda`. A lane with a non-finite input, multiplier or
/// result, or whose factorisation fails, is not accepted (its sample goes to [`solve`]).
#[inline(always)]
fn predict_lanes<const J: usize>(qp: &Qp, joints: &[usize], g: &Group<'_>, ln: &mut LaneWork) -> [bool; LANES] {
    let (j, v, m, n) = (dim::<J>(qp.rows), qp.vars, qp.muscles, g.n);
    let joints = &joints[..j];
    // 0 in a lane whose inputs are all finite, NaN otherwise (only the chosen joints' moment
    // arms are read, as in `solve_sample`).
    let mut bad = F::load_rows(&mut ln.tau[..n], g.tau, 0, LANES, n, 0);
    for r in 0..j {
        ln.b[r] = ln.tau[joints[r] - 1];
        bad += F::load_rows(&mut ln.at[r * m..(r + 1) * m], g.arms, 0, LANES, n * m, (joints[r] - 1) * m);
    }
    for i in 0..m {
        let mut c = F::zero();
        for r in 0..j {
            c = lane_max(c, lanewise(ln.at[r * m + i], f64::abs));
        }
        ln.colmax[i] = c;
    }
    if let Some(f) = g.bounds {
        bad += F::load_rows(&mut ln.scale[..m], f, 0, LANES, m, 0);
        for i in 0..m {
            let scale = ln.scale[i];
            ln.curv[i] = scale * scale / (2.0 * qp.weight[i]);
        }
    }
    // The active set's matrix and right-hand side.
    let k = &mut ln.k[..j * j];
    k.fill(F::zero());
    let step = &mut ln.lambda[..j];
    step.copy_from_slice(&ln.b[..j]);
    let at = &ln.at[..j * m];
    for i in 0..m {
        match ln.state[i] {
            FREE => {
                let c = ln.curv[i];
                for r1 in 0..j {
                    let c = at[r1 * m + i] * c;
                    for r2 in 0..=r1 {
                        k[r1 * j + r2] += c * at[r2 * m + i];
                    }
                }
            }
            AT_UPPER => {
                for r in 0..j {
                    step[r] -= at[r * m + i] * ln.scale[i];
                }
            }
            _ => {}
        }
    }
    // Reserve r's column is the unit vector of row r.
    for r in 0..v - m {
        k[r * j + r] += ln.curv[m + r];
    }
    let factored = cholesky::<J, F>(k, j);
    cholesky_solve::<J, F>(k, j, step);
    // x(λ) and the residual, as `Qp::primal`.
    let lambda = &ln.lambda[..j];
    let gt = &mut ln.gt[..j];
    let mut size = F::zero();
    for r in 0..j {
        bad += lambda[r] * 0.0;
        gt[r] = ln.b[r];
        size = lane_max(size, lanewise(ln.b[r], f64::abs));
    }
    for i in 0..m {
        let mut s = F::zero();
        for r in 0..j {
            s += at[r * m + i] * lambda[r];
        }
        let (curv, scale) = (ln.curv[i], ln.scale[i]);
        let y = s * curv;
        // As `Qp::var`: clipped to the bounds; the derivative is 0 at a bound but at the kink
        // y = 0.
        // (Selects without short-circuits, so that they vectorise.)
        let x = F(std::array::from_fn(|l| {
            let (y, f) = (y.0[l], scale.0[l]);
            let x = if y >= f { f } else { y };
            if y <= 0.0 {
                0.0
            } else {
                x
            }
        }));
        let d = F(std::array::from_fn(|l| {
            let (y, f, c) = (y.0[l], scale.0[l], curv.0[l]);
            if (y == 0.0) | ((y > 0.0) & (y < f)) {
                c
            } else {
                0.0
            }
        }));
        ln.x[i] = x;
        ln.d[i] = d;
        for r in 0..j {
            gt[r] -= at[r * m + i] * x;
        }
        size = lane_max(size, lanewise(x, f64::abs) * ln.colmax[i]);
    }
    for r in 0..v - m {
        let curv = ln.curv[m + r];
        let x = lambda[r] * curv;
        ln.x[m + r] = x;
        ln.d[m + r] = curv;
        gt[r] -= x;
        size = lane_max(size, lanewise(x, f64::abs));
    }
    let mut res = F::zero();
    for r in 0..j {
        bad += gt[r] * 0.0;
        res = lane_max(res, lanewise(gt[r], f64::abs));
    }
    std::array::from_fn(|l| factored.0[l] == 1.0 && bad.0[l] == 0.0 && res.0[l] <= 1e-12 * size.0[l])
}

/// [`write_sample`] for a group whose lanes were all accepted, lane-wise (p = 2): rows
/// `lo0..lo0 + LANES` of `out` from `ln`.
fn write_group(pr: &Problem<'_>, qp: &Qp, lo0: usize, ln: &LaneWork, out: &mut Buffers<'_>) {
    let (n, m, v) = (ln.tau.len(), qp.muscles, qp.vars);
    if let Some(b) = out.get_mut(Output::MuscleForces) {
        F::store_rows(b, lo0, LANES, m, 0, m, |i| ln.x[i]);
    }
    if let Some(b) = out.get_mut(Output::Activation) {
        F::store_rows(b, lo0, LANES, m, 0, m, |i| ln.x[i] / ln.scale[i]);
    }
    if let Some(b) = out.get_mut(Output::ReserveTorque) {
        let reserve = |c: usize| match pr.joints.iter().position(|&k| k == c + 1) {
            Some(i) if v > m => ln.x[m + i],
            _ => F::zero(),
        };
        F::store_rows(b, lo0, LANES, n, 0, n, reserve);
    }
    if let Some(b) = out.get_mut(Output::JointTorque) {
        F::store_rows(b, lo0, LANES, n, 0, n, |k| ln.tau[k]);
    }
    if let Some(b) = out.get_mut(Output::Objective) {
        // As `Qp::cost_at` for p = 2, summed in the same order.
        let mut cost = F::zero();
        for i in 0..v {
            let a = ln.x[i] / ln.scale[i];
            cost += if i < m { a * a * qp.weight[i] } else { a * a };
        }
        F::store_rows(b, lo0, LANES, 1, 0, 1, |_| cost);
    }
    if let Some(b) = out.get_mut(Output::Iterations) {
        F::store_rows(b, lo0, LANES, 1, 0, 1, |_| F::splat(1.0));
    }
    if let Some(b) = out.get_mut(Output::Status) {
        F::store_rows(b, lo0, LANES, 1, 0, 1, |_| F::splat(Status::Optimal as u8 as f64));
    }
}

/// [`predict_lanes`] for the problem's row count, compiled for the instruction set `isa`.
fn predict_group(isa: Isa, qp: &Qp, joints: &[usize], g: &Group<'_>, ln: &mut LaneWork) -> [bool; LANES] {
    macro_rules! by_rows {
        ($($j:literal)*) => {
            match qp.rows {
                $($j => predict_isa::<$j>(isa, qp, joints, g, ln),)*
                _ => predict_isa::<0>(isa, qp, joints, g, ln),
            }
        };
    }
    by_rows!(1 2 3 4 5 6 7 8 9)
}

#[inline(always)]
fn predict_isa<const J: usize>(isa: Isa, qp: &Qp, joints: &[usize], g: &Group<'_>, ln: &mut LaneWork) -> [bool; LANES] {
    match isa.supported_or_baseline() {
        // SAFETY: the CPU was detected to support AVX2 (AVX-512F implies it).
        #[cfg(target_arch = "x86_64")]
        Isa::Avx2 | Isa::Avx512 => unsafe { predict_avx2::<J>(qp, joints, g, ln) },
        _ => predict_lanes::<J>(qp, joints, g, ln),
    }
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn predict_avx2<const J: usize>(qp: &Qp, joints: &[usize], g: &Group<'_>, ln: &mut LaneWork) -> [bool; LANES] {
    predict_lanes::<J>(qp, joints, g, ln)
}

/// The muscle forces that meet the joint torques of every sample at the least cost.
///
/// `inputs` is built with [`Inputs::new`] (θ, θ̇, θ̈ and the external loads; no muscle forces:
/// they are what is estimated). See the module docs for the problem and the solver.
pub fn static_optimization(chain: &Chain, inputs: &Inputs<'_>, settings: &Settings<'_>) -> Result<StaticOptimization> {
    let big_n = inputs.n_samples(chain)?;
    let (n, m) = (chain.n_links(), chain.n_muscles());
    let mut r = StaticOptimization {
        n_samples: big_n,
        muscle_forces: vec![0.0; big_n * m],
        activation: vec![0.0; big_n * m],
        reserve_torque: vec![0.0; big_n * n],
        joint_torque: vec![0.0; big_n * n],
        objective: vec![0.0; big_n],
        iterations: vec![0.0; big_n],
        status: vec![0.0; big_n],
        settled: Settled::default(),
    };
    let out = Buffers::new()
        .with(Output::MuscleForces, &mut r.muscle_forces)
        .with(Output::Activation, &mut r.activation)
        .with(Output::ReserveTorque, &mut r.reserve_torque)
        .with(Output::JointTorque, &mut r.joint_torque)
        .with(Output::Objective, &mut r.objective)
        .with(Output::Iterations, &mut r.iterations)
        .with(Output::Status, &mut r.status);
    r.settled = static_optimization_into(chain, inputs, settings, out)?;
    Ok(r)
}

/// Per-worker scratch.
struct Scratch {
    tau: Vec<f64>,
    arms: Vec<f64>,
    qp: Qp,
    work: Work,
    lambda: Vec<f64>,
    warm: Vec<f64>,
    lanes: LaneWork,
    settled: Settled,
}

/// [`static_optimization`] into caller-provided buffers (any of the
/// [`STATIC_OPTIMIZATION`] outputs; those not given are not written). Returns how the
/// optimal samples were settled.
pub fn static_optimization_into(
    chain: &Chain,
    inputs: &Inputs<'_>,
    settings: &Settings<'_>,
    out: Buffers<'_>,
) -> Result<Settled> {
    if inputs.muscle_forces.is_some() {
        return Err(Error::UnusedInput {
            argument: "muscle_forces",
            algorithm: "static optimisation",
            found: "muscle forces (they are what it estimates)".into(),
        });
    }
    let big_n = inputs.validate(chain)?;
    let pr = problem(chain, big_n, settings)?;
    let dims = Dims::of(chain);
    out.check(big_n, &dims, &STATIC_OPTIMIZATION, "static optimisation")?;
    let (n, m) = (chain.n_links(), chain.n_muscles());
    let nj = pr.joints.len();
    let vars = m + if pr.reserves.is_some() { nj } else { 0 };
    let scratch = || {
        let qp = {
            let mut qp = Qp {
                rows: nj,
                vars,
                muscles: m,
                // The reserves' columns are unit vectors, set once.
                at: (0..nj * vars)
                    .map(|e| if e >= nj * m && (e - nj * m) % (nj + 1) == 0 { 1.0 } else { 0.0 })
                    .collect(),
                b: vec![0.0; nj],
                weight: pr.weights.iter().copied().chain(std::iter::repeat_n(1.0, vars - m)).collect(),
                // F_max of the model or of the call (NaN when given per sample, and set per
                // sample), then the reserves' ρ.
                scale: pr
                    .model_max
                    .iter()
                    .copied()
                    .chain(pr.reserves.iter().flat_map(|rho| pr.joints.iter().map(|&k| rho[k - 1])))
                    .collect(),
                exponent: pr.exponent,
                quadratic: pr.exponent == 2.0 || pr.exponent == 1.0,
                offset: vec![0.0; vars],
                prox: pr.exponent == 1.0,
                curv: Vec::new(),
                colmax: Vec::new(),
            };
            qp.curvatures();
            qp.column_sizes();
            qp
        };
        Scratch {
            tau: vec![0.0; CHUNK * n],
            arms: vec![0.0; CHUNK * n * m],
            lanes: LaneWork::new(&qp, n),
            qp,
            work: Work::default(),
            lambda: vec![0.0; nj],
            warm: vec![0.0; nj],
            settled: Settled::default(),
        }
    };
    // p = 2 settles most samples of a trajectory by the previous sample's active set, which
    // is tried on four samples at once.
    let grouped = pr.exponent == 2.0;
    let isa = Isa::detect();
    let settled = std::sync::Mutex::new(Settled::default());
    crate::par::run(big_n, CHUNK, settings.parallelism, &dims, out, scratch, |sc, a, b, mut o| {
        let mut first = Ok(());
        let mut s0 = a;
        while s0 < b {
            // Each chunk starts cold, so that the results do not depend on how the batch is
            // shared among threads.
            sc.lambda.fill(0.0);
            sc.work.forget();
            let s1 = (s0 + CHUNK).min(b);
            let k = s1 - s0;
            let window = inputs.window(chain, s0, s1);
            let tau = &mut sc.tau[..k * n];
            let one = Options { parallelism: Parallelism::Sequential, ..Default::default() };
            inverse_dynamics_into(chain, &window, &one, Buffers::new().with(Output::JointTorque, tau))?;
            let arms = &mut sc.arms[..k * n * m];
            match pr.moment_arms {
                Some(r) => arms.copy_from_slice(&r[s0 * n * m..s1 * n * m]),
                None => {
                    if let Err(e) = moment_arms_into(chain, window.theta, Parallelism::Sequential, arms) {
                        // Coincident attachments: reported for the earliest sample.
                        first = crate::error::earliest(first, Err(shift(e, s0)));
                    }
                }
            }
            // The lane of the last group that holds the previous sample's solution, when it
            // is not in `sc.work`: the next group reads its active set there, and it is
            // moved to `sc.work` only before a sample is solved on its own.
            let mut held: Option<usize> = None;
            let mut s = s0;
            while s < s1 {
                if !(grouped && (held.is_some() || sc.work.known) && s + LANES <= s1) {
                    if let Some(h) = held.take() {
                        sc.lanes.restore(h, &mut sc.work, &mut sc.lambda);
                    }
                    solve_sample(chain, &pr, sc, s, s - s0, s - a, &mut o);
                    s += 1;
                    continue;
                }
                let l = s - s0;
                let group = Group {
                    tau: &sc.tau[l * n..(l + LANES) * n],
                    arms: &sc.arms[l * n * m..(l + LANES) * n * m],
                    bounds: match pr.max_forces {
                        MaxForces::PerSample(f) => Some(&f[s * m..(s + LANES) * m]),
                        _ => None,
                    },
                    n,
                };
                // The last group's solutions are kept: a refused first lane starts from its
                // held one.
                sc.lanes.keep();
                match held.as_mut() {
                    Some(h) => {
                        *h += LANES;
                        sc.lanes.active_set(*h);
                    }
                    None => active_set(&sc.qp, &sc.work, &mut sc.lanes.state),
                }
                let accepted = predict_group(isa, &sc.qp, &pr.joints, &group, &mut sc.lanes);
                if accepted == [true; LANES] {
                    write_group(&pr, &sc.qp, s - a, &sc.lanes, &mut o);
                    sc.settled.four_sample_prediction += LANES;
                    held = Some(LANES - 1);
                    s += LANES;
                    continue;
                }
                for (q, &ok) in accepted.iter().enumerate() {
                    if ok {
                        sc.lanes.extract(q);
                        let tau = &sc.tau[(l + q) * n..(l + q + 1) * n];
                        let (x, scale) = (&sc.lanes.xs, &sc.lanes.ss);
                        write_sample(&pr, &sc.qp, s + q - a, x, scale, tau, Status::Optimal, 1, &mut o);
                        sc.settled.four_sample_prediction += 1;
                        held = Some(q);
                    } else {
                        if let Some(h) = held.take() {
                            sc.lanes.restore(h, &mut sc.work, &mut sc.lambda);
                        }
                        solve_sample(chain, &pr, sc, s + q, l + q, s + q - a, &mut o);
                    }
                }
                s += LANES;
            }
            s0 = s1;
        }
        settled.lock().unwrap_or_else(|e| e.into_inner()).add(std::mem::take(&mut sc.settled));
        first
    })?;
    Ok(settled.into_inner().unwrap_or_else(|e| e.into_inner()))
}

/// The sample index of an error found in a window starting at `s0`, in the whole batch.
fn shift(e: Error, s0: usize) -> Error {
    match e {
        Error::CoincidentAttachments { sample, muscle, name, distance, tolerance } => {
            Error::CoincidentAttachments { sample: sample + s0, muscle, name, distance, tolerance }
        }
        e => e,
    }
}

/// Build and solve sample `s` (row `l` of the scratch's window, row `lo` of `out`).
fn solve_sample(
    chain: &Chain,
    pr: &Problem<'_>,
    sc: &mut Scratch,
    s: usize,
    l: usize,
    lo: usize,
    out: &mut Buffers<'_>,
) {
    let (n, m) = (chain.n_links(), chain.n_muscles());
    let Scratch { tau, arms, qp, work, lambda, warm, settled, .. } = sc;
    let (nj, v) = (qp.rows, qp.vars);
    let tau = &tau[l * n..(l + 1) * n];
    let arms = &arms[l * n * m..(l + 1) * n * m];
    let mut finite = tau.iter().all(|x| x.is_finite());
    qp.colmax[..m].fill(0.0);
    for (i, &k) in pr.joints.iter().enumerate() {
        qp.b[i] = tau[k - 1];
        let row = &arms[(k - 1) * m..k * m];
        for (mi, &x) in row.iter().enumerate() {
            finite &= x.is_finite();
            qp.at[mi * nj + i] = x;
            qp.colmax[mi] = qp.colmax[mi].max(x.abs());
        }
    }
    if let MaxForces::PerSample(f) = pr.max_forces {
        // The bounds of this sample (the others are set once per worker).
        qp.scale[..m].copy_from_slice(&f[s * m..(s + 1) * m]);
        finite &= qp.scale[..m].iter().all(|x| x.is_finite());
        if finite {
            qp.curvatures();
        }
    }
    let (status, iterations) = if finite {
        warm.copy_from_slice(lambda);
        let (st, it) = if pr.exponent == 1.0 { solve_linear(qp, lambda, work) } else { solve(qp, lambda, work) };
        if st == Status::Optimal {
            settled.count(work.path);
        } else {
            work.forget();
            // The next sample starts from the last good multipliers.
            lambda.copy_from_slice(warm);
            if !lambda.iter().all(|x| x.is_finite()) {
                lambda.fill(0.0);
            }
        }
        (st, it)
    } else {
        (Status::NonFiniteInput, 0)
    };
    write_sample(pr, qp, lo, &work.x[..v], &qp.scale[..v], tau, status, iterations, out);
}

/// Write sample `lo` of `out`: its variables `x` (the muscles', then the reserves') with
/// their scales (F_max, ρ), its joint torques, status and iteration count; NaN but for the
/// torques, iterations and status when it is not optimal.
#[allow(clippy::too_many_arguments)]
#[inline]
fn write_sample(
    pr: &Problem<'_>,
    qp: &Qp,
    lo: usize,
    x: &[f64],
    scale: &[f64],
    tau: &[f64],
    status: Status,
    iterations: usize,
    out: &mut Buffers<'_>,
) {
    let (n, m, v) = (tau.len(), qp.muscles, qp.vars);
    let ok = status == Status::Optimal;
    let nan = f64::NAN;
    if let Some(b) = out.get_mut(Output::MuscleForces) {
        for mi in 0..m {
            b[lo * m + mi] = if ok { x[mi] } else { nan };
        }
    }
    if let Some(b) = out.get_mut(Output::Activation) {
        for mi in 0..m {
            b[lo * m + mi] = if ok { x[mi] / scale[mi] } else { nan };
        }
    }
    if let Some(b) = out.get_mut(Output::ReserveTorque) {
        let row = &mut b[lo * n..(lo + 1) * n];
        row.fill(if ok { 0.0 } else { nan });
        if ok && v > m {
            for (i, &k) in pr.joints.iter().enumerate() {
                row[k - 1] = x[m + i];
            }
        }
    }
    if let Some(b) = out.get_mut(Output::JointTorque) {
        b[lo * n..(lo + 1) * n].copy_from_slice(tau);
    }
    if let Some(b) = out.get_mut(Output::Objective) {
        b[lo] = if ok { (0..v).map(|i| Qp::cost_at(qp, i, x[i], scale[i])).sum() } else { nan };
    }
    if let Some(b) = out.get_mut(Output::Iterations) {
        b[lo] = iterations as f64;
    }
    if let Some(b) = out.get_mut(Output::Status) {
        b[lo] = status as u8 as f64;
    }
}

impl Work {
    /// The solution of the last [`solve`] or [`solve_linear`]: the muscles' forces, then the
    /// reserves' torques (the values the batch writes for a sample).
    pub fn solution(&self) -> &[f64] {
        &self.x
    }
}

/// How the optimal samples of a batch were settled: the number each of the solver's paths
/// settled (they sum to the number of optimal samples). Every path ends at the same optimum,
/// to rounding, and each proves what it returns; they differ in cost (see the module docs:
/// about 2,300 instructions a sample, all stages, settled four at a time, against about
/// 6,600 with Newton's method alone), so these counts say why a batch is fast or slow. Each
/// chunk of 256 samples starts cold, and the counts do not depend on the thread count.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Hash)]
pub struct Settled {
    /// p = 2: by the active set of the sample before a group of four, tried on the four at
    /// once (one SIMD lane each).
    pub four_sample_prediction: usize,
    /// p = 2: by the previous sample's active set, tried on this sample alone.
    pub prediction: usize,
    /// By Newton's method on the dual.
    pub newton: usize,
    /// By Newton's method, ended by the exact solution of the active set it reached (an
    /// ill-conditioned or degenerate one).
    pub exact_active_set: usize,
    /// p = 1: by the exact solution of the active set a proximal step reached.
    pub linear_active_set: usize,
    /// p = 1: by the closing of the duality gap.
    pub duality_gap: usize,
}

impl Settled {
    /// The counts and their names, in the order of the fields.
    pub fn counts(&self) -> [(&'static str, usize); 6] {
        [
            ("four_sample_prediction", self.four_sample_prediction),
            ("prediction", self.prediction),
            ("newton", self.newton),
            ("exact_active_set", self.exact_active_set),
            ("linear_active_set", self.linear_active_set),
            ("duality_gap", self.duality_gap),
        ]
    }

    fn add(&mut self, o: Settled) {
        self.four_sample_prediction += o.four_sample_prediction;
        self.prediction += o.prediction;
        self.newton += o.newton;
        self.exact_active_set += o.exact_active_set;
        self.linear_active_set += o.linear_active_set;
        self.duality_gap += o.duality_gap;
    }

    fn count(&mut self, path: Path) {
        *match path {
            Path::Prediction => &mut self.prediction,
            Path::Newton => &mut self.newton,
            Path::ExactActiveSet => &mut self.exact_active_set,
            Path::LinearActiveSet => &mut self.linear_active_set,
            Path::DualityGap => &mut self.duality_gap,
        } += 1;
    }
}

/// The path that settled a solve of one sample (the four-sample prediction is counted apart).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
enum Path {
    Prediction,
    #[default]
    Newton,
    ExactActiveSet,
    LinearActiveSet,
    DualityGap,
}

/// The exact step of the Newton loop's line search for quadratic terms: the t ≥ 0 that
/// maximises the dual along `lambda` + t · `step`: 0 if it does not ascend; if it ascends
/// without bound, ∞ or a step far past the last breakpoint (the slope's rate, zero there, can
/// be left at rounding size); where the dual is flat from its maximum on (no torque along the
/// step, every muscle clipped), ∞ or a step from there on: the line search, taking steps
/// below 1 only, treats these alike.
/// Exposed for the tests, which check it against bisection; not part of the API.
#[doc(hidden)]
pub fn exact_line_step(qp: &Qp, lambda: &[f64], step: &[f64]) -> f64 {
    let mut w = Work::default();
    w.size(qp.rows, qp.vars);
    w.step[..qp.rows].copy_from_slice(&step[..qp.rows]);
    exact_step::<0>(qp, lambda, &mut w)
}

/// The exact solution of the active set of `x` (each variable at a bound stays there, the
/// others solve the equalities), as the Newton loop's `polish` finds it: its forces and
/// multipliers when they meet the KKT conditions, else None. Exposed for the tests; not part
/// of the API.
#[doc(hidden)]
pub fn exact_active_set(qp: &Qp, x: &[f64]) -> Option<(Vec<f64>, Vec<f64>)> {
    let mut w = Work::default();
    w.size(qp.rows, qp.vars);
    w.x[..qp.vars].copy_from_slice(&x[..qp.vars]);
    let mut lambda = vec![0.0; qp.rows];
    polish::<0>(qp, &mut lambda, &mut w).then(|| (w.x[..qp.vars].to_vec(), lambda))
}

/// For p = 1: the exact solution of the active set of `x` (each muscle at a bound stays
/// there, the free ones and the reserves solve the linear programme's stationarity and the
/// equalities; a free muscle whose column depends on the others' is held at its force), as
/// the proximal steps' finish finds it: its forces and multipliers when they
/// meet the linear programme's KKT conditions, else None. Exposed for the tests; not part of
/// the API.
#[doc(hidden)]
pub fn linear_active_set(qp: &Qp, x: &[f64]) -> Option<(Vec<f64>, Vec<f64>)> {
    let mut w = Work::default();
    w.size(qp.rows, qp.vars);
    w.x[..qp.vars].copy_from_slice(&x[..qp.vars]);
    let mut lambda = vec![0.0; qp.rows];
    qp.finish_linear(&mut lambda, &mut w).then(|| (w.x[..qp.vars].to_vec(), lambda))
}

/// For p = 1: whether forces `x` and multipliers `lambda` close the linear programme's
/// duality gap, as the proximal steps' second test decides it. Exposed for the tests; not
/// part of the API.
#[doc(hidden)]
pub fn linear_gap_closed(qp: &Qp, x: &[f64], lambda: &[f64]) -> bool {
    let mut w = Work::default();
    w.size(qp.rows, qp.vars);
    w.x[..qp.vars].copy_from_slice(&x[..qp.vars]);
    qp.gap_closed(lambda, &w)
}
