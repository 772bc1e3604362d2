//! The vectorised engine: the same sums as [`crate::engine`], evaluated for [`LANES`]
//! samples at once (one SIMD lane per sample).
//!
//! Row-major inputs are read in blocks of [`LANES`] samples and transposed into per-link lane
//! vectors held in a small scratch that stays in L1 cache, so the cost per link does not grow
//! with n; outputs are written back row-major. A last, partial block is padded by repeating
//! its last sample, and only its real samples are written, so every sample is computed by
//! the same code whatever its position in the batch.
//!
//! Sines and cosines come from [`sin_cos`], a branch-free polynomial evaluation that
//! vectorises (within about one unit in the last place of the C library's for
//! |θ| < 8·10⁵ rad; beyond that, lanes fall back to the library). A sample with a non-finite
//! input gets NaN in every output, as in the scalar kernel. The kernel is compiled for
//! the baseline target and, on x86-64, also with AVX2 and with AVX-512 enabled; the widest the
//! CPU supports is chosen at run time. No floating-point contraction happens in any variant,
//! so all three give bit-identical results.

use std::ops::{Add, AddAssign, Div, Mul, Neg, Sub, SubAssign};

use crate::batch::{Formulation, Inputs, OutputsMut, PointFrame};
use crate::engine::COINCIDENT_TOLERANCE;
use crate::error::{Error, Result};
use crate::model::Chain;

/// Samples per block.
pub const LANES: usize = 4;

/// One value per lane.
#[derive(Clone, Copy, Debug, PartialEq)]
#[repr(C, align(32))]
pub struct F(pub [f64; LANES]);

macro_rules! lanewise {
    ($tr:ident, $f:ident, $op:tt) => {
        impl $tr for F {
            type Output = F;
            #[inline(always)]
            fn $f(self, o: F) -> F {
                F(std::array::from_fn(|i| self.0[i] $op o.0[i]))
            }
        }
        impl $tr<f64> for F {
            type Output = F;
            #[inline(always)]
            fn $f(self, o: f64) -> F {
                F(std::array::from_fn(|i| self.0[i] $op o))
            }
        }
    };
}
lanewise!(Add, add, +);
lanewise!(Sub, sub, -);
lanewise!(Mul, mul, *);
lanewise!(Div, div, /);

impl Neg for F {
    type Output = F;
    #[inline(always)]
    fn neg(self) -> F {
        F(std::array::from_fn(|i| -self.0[i]))
    }
}
impl AddAssign for F {
    #[inline(always)]
    fn add_assign(&mut self, o: F) {
        *self = *self + o;
    }
}
impl SubAssign for F {
    #[inline(always)]
    fn sub_assign(&mut self, o: F) {
        *self = *self - o;
    }
}

impl F {
    /// Every lane `v`.
    #[inline(always)]
    pub fn splat(v: f64) -> F {
        F([v; LANES])
    }
    /// Zero in every lane.
    #[inline(always)]
    pub fn zero() -> F {
        F([0.0; LANES])
    }
    #[inline(always)]
    fn sqrt(self) -> F {
        F(std::array::from_fn(|i| self.0[i].sqrt()))
    }
}

/// The evaluation behind [`sin_cos`]: the sine and cosine of each lane, and whether any lane
/// has |x| ≥ [`LARGE`] (whose results must then be replaced).
// The constants are written with every digit of their published form.
#[allow(clippy::excessive_precision)]
#[inline(always)]
fn sin_cos_lanes(x: &[f64; LANES]) -> ([f64; LANES], [f64; LANES], bool) {
    // π/2 = PIO2_1 + PIO2_2 + PIO2_3 + …, each with 33 significant bits (fdlibm's split).
    const PIO2_1: f64 = 1.570_796_326_734_125_614_17e0;
    const PIO2_2: f64 = 6.077_100_506_303_965_976_60e-11;
    const PIO2_3: f64 = 2.022_266_248_711_166_455_80e-21;
    const TWO_OVER_PI: f64 = std::f64::consts::FRAC_2_PI;
    const ROUND: f64 = 6_755_399_441_055_744.0; // 1.5 · 2^52: adding it rounds to an integer
    const S1: f64 = -1.666_666_666_666_663_243_48e-1;
    const S2: f64 = 8.333_333_333_322_489_461_24e-3;
    const S3: f64 = -1.984_126_982_985_794_931_34e-4;
    const S4: f64 = 2.755_731_370_707_006_767_89e-6;
    const S5: f64 = -2.505_076_025_340_686_341_95e-8;
    const S6: f64 = 1.589_690_995_211_550_102_21e-10;
    const C1: f64 = 4.166_666_666_666_660_190_37e-2;
    const C2: f64 = -1.388_888_888_887_410_957_49e-3;
    const C3: f64 = 2.480_158_728_947_672_941_78e-5;
    const C4: f64 = -2.755_731_435_139_066_330_35e-7;
    const C5: f64 = 2.087_572_321_298_174_827_90e-9;
    const C6: f64 = -1.135_964_755_778_819_482_65e-11;

    // The constants, one full vector each, read through a reference the compiler cannot see
    // through: it then uses each straight from memory as an operand, instead of
    // re-broadcasting it from a scalar into a register before every use (there are not
    // enough vector registers to keep them all), which costs an instruction per use.
    #[repr(C, align(32))]
    struct Table([[f64; LANES]; 18]);
    static TABLE: Table = Table([
        [TWO_OVER_PI; LANES],
        [ROUND; LANES],
        [PIO2_1; LANES],
        [PIO2_2; LANES],
        [PIO2_3; LANES],
        [S1; LANES],
        [S2; LANES],
        [S3; LANES],
        [S4; LANES],
        [S5; LANES],
        [S6; LANES],
        [C1; LANES],
        [C2; LANES],
        [C3; LANES],
        [C4; LANES],
        [C5; LANES],
        [C6; LANES],
        [0.5; LANES],
    ]);
    let t = &std::hint::black_box(&TABLE).0;
    let mut s = [0.0; LANES];
    let mut c = [0.0; LANES];
    let mut large = false;
    for i in 0..LANES {
        let k = |j: usize| t[j][i];
        let (two_over_pi, round, pio2_1, pio2_2, pio2_3) = (k(0), k(1), k(2), k(3), k(4));
        let (s1, s2, s3, s4, s5, s6) = (k(5), k(6), k(7), k(8), k(9), k(10));
        let (c1, c2, c3, c4, c5, c6) = (k(11), k(12), k(13), k(14), k(15), k(16));
        let half = k(17);
        let xi = x[i];
        let shifted = xi * two_over_pi + round;
        let q = shifted.to_bits();
        let fnum = shifted - round;
        let y = ((xi - fnum * pio2_1) - fnum * pio2_2) - fnum * pio2_3;
        // The polynomials in z = y² by Estrin's scheme (pairs of terms, then powers z², z⁴),
        // whose chain of dependent operations is half as long as Horner's.
        let z = y * y;
        let z2 = z * z;
        let z4 = z2 * z2;
        let ps = ((s1 + s2 * z) + z2 * (s3 + s4 * z)) + z4 * (s5 + s6 * z);
        let sy = y + (z * y) * ps;
        let pc = ((c1 + c2 * z) + z2 * (c3 + c4 * z)) + z4 * (c5 + c6 * z);
        let hz = half * z;
        let w = 1.0 - hz;
        let cy = w + (((1.0 - w) - hz) + z2 * pc);
        // Quadrant q mod 4: (sin, cos) = (s, c), (c, −s), (−s, −c), (−c, s).
        let swap = q & 1 == 1;
        let (a, b) = if swap { (cy, sy) } else { (sy, cy) };
        let sin_neg = q & 2 == 2;
        let cos_neg = (q.wrapping_add(1)) & 2 == 2;
        s[i] = if sin_neg { -a } else { a };
        c[i] = if cos_neg { -b } else { b };
        large |= xi.abs() >= LARGE;
    }
    (s, c, large)
}

/// |x| from which a lane's sine and cosine come from the C library.
const LARGE: f64 = 8.0e5;

/// Sine and cosine of every lane.
///
/// Range reduction by multiples of π/2 in three parts (each exact in its product for
/// |x| < 2²⁰·π/2), then the classic minimax polynomials on [−π/4, π/4] (the coefficients of
/// the fdlibm kernels `__kernel_sin` and `__kernel_cos`, Sun Microsystems 1993) evaluated by
/// Estrin's scheme, then the quadrant's swap and signs, all branch-free. NaN and ±∞ give NaN.
/// Lanes with |x| ≥ 8·10⁵ are recomputed with the C library.
#[inline(always)]
pub fn sin_cos(x: F) -> (F, F) {
    let (s, c, large) = sin_cos_lanes(&x.0);
    if large {
        return large_lanes(x, F(s), F(c), LARGE);
    }
    (F(s), F(c))
}

/// Recompute the lanes with |x| ≥ `large` with the C library. Out of line and cold: inlined,
/// the compiler may evaluate the library's sine and cosine of every lane on every call
/// (they have no side effects) and only then select, which makes the kernel several times
/// slower.
#[cold]
#[inline(never)]
fn large_lanes(x: F, mut s: F, mut c: F, large: f64) -> (F, F) {
    for i in 0..LANES {
        if x.0[i].abs() >= large {
            (s.0[i], c.0[i]) = x.0[i].sin_cos();
        }
    }
    (s, c)
}

/// [`sin_cos`] of one number: the same bits as in a lane of the vectorised kernel.
#[inline]
pub fn sin_cos_one(x: f64) -> (f64, f64) {
    let (s, c) = sin_cos(F::splat(x));
    (s.0[0], c.0[0])
}

/// A 2-vector of lanes.
#[derive(Clone, Copy, Debug)]
struct V {
    x: F,
    y: F,
}

impl V {
    #[inline(always)]
    fn zero() -> V {
        V { x: F::zero(), y: F::zero() }
    }
    #[inline(always)]
    fn splat(p: [f64; 2]) -> V {
        V { x: F::splat(p[0]), y: F::splat(p[1]) }
    }
    #[inline(always)]
    fn add(self, o: V) -> V {
        V { x: self.x + o.x, y: self.y + o.y }
    }
    #[inline(always)]
    fn sub(self, o: V) -> V {
        V { x: self.x - o.x, y: self.y - o.y }
    }
    #[inline(always)]
    fn scale(self, s: F) -> V {
        V { x: self.x * s, y: self.y * s }
    }
    #[inline(always)]
    fn scale1(self, s: f64) -> V {
        V { x: self.x * s, y: self.y * s }
    }
    /// `k̂ × self`.
    #[inline(always)]
    fn perp(self) -> V {
        V { x: -self.y, y: self.x }
    }
    /// `(self × o) · k̂`.
    #[inline(always)]
    fn cross(self, o: V) -> F {
        self.x * o.y - self.y * o.x
    }
}

/// Per-worker scratch: lane vectors per body and joint.
pub struct BlockScratch {
    u: Vec<V>,
    j: Vec<V>,
    ac: Vec<V>,
    d: Vec<V>,
    m_own: Vec<F>,
    prefix: Vec<V>,
    fm: Vec<V>,
    tm: Vec<F>,
    /// τ_k and the intersegmental force at joint k of the block, staged for the outputs.
    tau: Vec<F>,
    phi: Vec<V>,
    /// The block's θ, θ̇ and θ̈ per link, transposed from the row-major inputs.
    th: Vec<F>,
    thd: Vec<F>,
    thdd: Vec<F>,
    /// Whether `fm` and `tm` may hold a previous block's muscle loads.
    muscles_dirty: bool,
    /// 0 in a lane whose inputs are all finite, NaN otherwise: the sum of `x − x` over
    /// every input value read.
    bad: F,
}

impl BlockScratch {
    /// The number of links of the chains this scratch fits.
    pub fn n_links(&self) -> usize {
        self.u.len().saturating_sub(2)
    }

    /// A scratch that fits no chain, allocating nothing (a placeholder).
    pub(crate) fn empty() -> Self {
        Self::sized(0)
    }

    /// Scratch sized for a chain.
    pub fn new(chain: &Chain) -> Self {
        Self::sized(chain.n_links() + 2)
    }

    fn sized(b: usize) -> Self {
        BlockScratch {
            u: vec![V::zero(); b],
            j: vec![V::zero(); b],
            ac: vec![V::zero(); b],
            d: vec![V::zero(); b],
            m_own: vec![F::zero(); b],
            prefix: vec![V::zero(); b],
            fm: vec![V::zero(); b],
            tm: vec![F::zero(); b],
            tau: vec![F::zero(); b],
            phi: vec![V::zero(); b],
            th: vec![F::zero(); b],
            thd: vec![F::zero(); b],
            thdd: vec![F::zero(); b],
            muscles_dirty: false,
            bad: F::zero(),
        }
    }
}

/// Which instruction set the kernel runs with.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Isa {
    /// The compilation target's baseline.
    Baseline,
    /// x86-64 with AVX2.
    Avx2,
    /// x86-64 with AVX-512F.
    Avx512,
}

impl Isa {
    /// The widest instruction set this CPU supports.
    pub fn detect() -> Isa {
        #[cfg(target_arch = "x86_64")]
        {
            if std::arch::is_x86_feature_detected!("avx512f") {
                return Isa::Avx512;
            }
            if std::arch::is_x86_feature_detected!("avx2") {
                return Isa::Avx2;
            }
        }
        Isa::Baseline
    }
}

/// The vectorised kernel over a batch's inputs.
pub struct BlockKernel<'c, 'i> {
    chain: &'c Chain,
    inputs: Inputs<'i>,
    formulation: Formulation,
    n_samples: usize,
    isa: Isa,
}

impl<'c, 'i> BlockKernel<'c, 'i> {
    /// A kernel over a batch (its shapes and tensions are checked here), with the widest
    /// instruction set available.
    pub fn new(chain: &'c Chain, inputs: &Inputs<'i>, formulation: Formulation) -> Result<Self> {
        Self::with_isa(chain, inputs, formulation, Isa::detect())
    }

    /// A kernel with a given instruction set (one this CPU does not support falls back to
    /// the baseline); the batch's shapes and tensions are checked here.
    pub fn with_isa(chain: &'c Chain, inputs: &Inputs<'i>, formulation: Formulation, isa: Isa) -> Result<Self> {
        inputs.validate(chain)?;
        Ok(Self::prepared(chain, inputs, formulation, isa))
    }

    /// A kernel over inputs the caller has validated.
    pub(crate) fn prepared(chain: &'c Chain, inputs: &Inputs<'i>, formulation: Formulation, isa: Isa) -> Self {
        let supported = match isa {
            Isa::Baseline => true,
            #[cfg(target_arch = "x86_64")]
            Isa::Avx2 => std::arch::is_x86_feature_detected!("avx2"),
            #[cfg(target_arch = "x86_64")]
            Isa::Avx512 => std::arch::is_x86_feature_detected!("avx512f"),
            #[cfg(not(target_arch = "x86_64"))]
            _ => false,
        };
        let n_samples = inputs.theta.len() / chain.n_links();
        BlockKernel { chain, inputs: *inputs, formulation, isa: if supported { isa } else { Isa::Baseline }, n_samples }
    }

    /// Evaluate samples `start..end`; `out` holds exactly those samples, `sc` was made for
    /// this chain (both are checked).
    pub fn run(&self, sc: &mut BlockScratch, start: usize, end: usize, out: OutputsMut<'_>) -> Result<()> {
        let n = self.chain.n_links();
        crate::batch::check_run(self.n_samples, start, end, sc.n_links(), n, &out)?;
        self.run_unchecked(sc, start, end, out)
    }

    /// [`BlockKernel::run`] on a range and buffers the caller has checked.
    pub(crate) fn run_unchecked(
        &self,
        sc: &mut BlockScratch,
        start: usize,
        end: usize,
        out: OutputsMut<'_>,
    ) -> Result<()> {
        match self.isa {
            // SAFETY: `prepared` only keeps an instruction set the CPU was detected to support.
            #[cfg(target_arch = "x86_64")]
            Isa::Avx512 => unsafe { self.run_avx512(sc, start, end, out) },
            // SAFETY: as above.
            #[cfg(target_arch = "x86_64")]
            Isa::Avx2 => unsafe { self.run_avx2(sc, start, end, out) },
            _ => self.run_generic(sc, start, end, out),
        }
    }

    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx512f")]
    unsafe fn run_avx512(&self, sc: &mut BlockScratch, start: usize, end: usize, out: OutputsMut<'_>) -> Result<()> {
        self.run_generic(sc, start, end, out)
    }

    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    unsafe fn run_avx2(&self, sc: &mut BlockScratch, start: usize, end: usize, out: OutputsMut<'_>) -> Result<()> {
        self.run_generic(sc, start, end, out)
    }

    #[inline(always)]
    fn run_generic(&self, sc: &mut BlockScratch, start: usize, end: usize, mut out: OutputsMut<'_>) -> Result<()> {
        let mut first: Option<Error> = None;
        let mut s0 = start;
        while s0 < end {
            let valid = LANES.min(end - s0);
            let r = self.block(sc, s0, valid);
            if let (Err(e), None) = (r, &first) {
                first = Some(e);
            }
            self.write(sc, s0 - start, valid, &mut out);
            if sc.bad.0.iter().any(|b| b.is_nan()) {
                for lane in 0..valid {
                    if sc.bad.0[lane].is_nan() {
                        out.fill_nan(s0 - start + lane, self.chain.n_links());
                    }
                }
            }
            s0 += LANES;
        }
        first.map_or(Ok(()), Err)
    }

    /// Gather `per` values of sample `s0 + l` starting at `offset` within its row, for each
    /// lane (partial blocks repeat their last sample).
    /// …and add `x − x` to `bad` (0 for a finite value, NaN otherwise).
    #[allow(clippy::eq_op)] // x − x is the point: it is NaN exactly when x is not finite
    #[inline(always)]
    fn gather(bad: &mut F, v: &[f64], s0: usize, valid: usize, per: usize, offset: usize) -> F {
        let x = F(std::array::from_fn(|l| v[(s0 + l.min(valid - 1)) * per + offset]));
        *bad += x - x;
        x
    }

    /// Transpose the rows of `n` values of the block's samples into one lane vector per
    /// value (partial blocks repeat their last sample), adding `x − x` to `bad` as
    /// [`Self::gather`] does.
    #[allow(clippy::eq_op)]
    #[inline(always)]
    fn transpose_in(bad: &mut F, dst: &mut [F], v: &[f64], s0: usize, valid: usize, n: usize) {
        let row = |l: usize| &v[(s0 + l.min(valid - 1)) * n..][..n];
        let (r0, r1, r2, r3) = (row(0), row(1), row(2), row(3));
        let mut acc = F::zero();
        for ((((d, &a), &b), &c), &e) in dst[..n].iter_mut().zip(r0).zip(r1).zip(r2).zip(r3) {
            let x = F([a, b, c, e]);
            acc += x - x;
            *d = x;
        }
        *bad += acc;
    }

    #[inline(always)]
    fn world(sc: &BlockScratch, b: usize, p: V) -> V {
        if b == 0 {
            p
        } else {
            let u = sc.u[b];
            sc.j[b].add(u.scale(p.x)).add(u.perp().scale(p.y))
        }
    }

    #[inline(always)]
    fn block(&self, sc: &mut BlockScratch, s0: usize, valid: usize) -> Result<()> {
        let ch = self.chain;
        let inp = &self.inputs;
        let n = ch.n_links();
        // Slices of known length, so that indexing by a link needs no check.
        let (l, m, com, ic) = (&ch.lengths()[..=n], &ch.masses()[..=n], &ch.coms()[..=n], &ch.inertias()[..=n]);
        let has_contacts =
            inp.contact_forces.is_some() || inp.contact_moments.is_some() || inp.contact_points.is_some();
        // Joint positions are needed only to place contact points and muscle attachments.
        let need_j = has_contacts || inp.muscle_forces.is_some();
        let mut bad = F::zero();
        let mut g = V::splat(ch.gravity());
        if let Some(a) = inp.base_acceleration {
            g = g.sub(V {
                x: Self::gather(&mut bad, a, s0, valid, 2, 0),
                y: Self::gather(&mut bad, a, s0, valid, 2, 1),
            });
        }
        {
            let BlockScratch { u, j: jv, ac, d, m_own, th, thd, thdd, .. } = &mut *sc;
            Self::transpose_in(&mut bad, th, inp.theta, s0, valid, n);
            Self::transpose_in(&mut bad, thd, inp.theta_dot, s0, valid, n);
            Self::transpose_in(&mut bad, thdd, inp.theta_ddot, s0, valid, n);
            d[0] = g.scale1(-m[0]);
            m_own[0] = F::zero();
            // Every per-link slice has exactly n entries, so that indexing by a link needs
            // no check.
            let (th, thd, thdd) = (&th[..n], &thd[..n], &thdd[..n]);
            let (l, m, com, ic) = (&l[1..=n], &m[1..=n], &com[1..=n], &ic[1..=n]);
            let (u, ac, d, m_own) = (&mut u[1..=n], &mut ac[1..=n], &mut d[1..=n], &mut m_own[1..=n]);
            // Sines and cosines first, in a pass of their own: each is a long chain of
            // dependent operations, and independent links let the processor overlap them.
            for (u, &t) in u.iter_mut().zip(th) {
                let (sn, cs) = sin_cos(t);
                *u = V { x: cs, y: sn };
            }
            let mut j = V::zero();
            let mut aj = V::zero();
            for i in 0..n {
                let w1 = thdd[i];
                let w2 = thd[i] * thd[i];
                let u = u[i];
                let w = u.perp();
                let r = u.scale1(com[i][0]).add(w.scale1(com[i][1]));
                let a = aj.add(r.perp().scale(w1)).sub(r.scale(w2));
                ac[i] = a;
                let f = a.sub(g).scale1(m[i]);
                d[i] = f;
                m_own[i] = w1 * ic[i] + r.cross(f);
                if need_j {
                    jv[i + 1] = j;
                    j = j.add(u.scale1(l[i]));
                }
                aj = aj.add(w.scale(w1 * l[i]).sub(u.scale(w2 * l[i])));
            }
            if need_j {
                jv[n + 1] = j;
            }
        }

        // Contact points are read whenever they are given, so that a non-finite one is seen.
        if has_contacts {
            let nc = ch.n_contacts();
            for c in 0..nc {
                let b = ch.contact_bodies()[c];
                let r = match inp.contact_forces {
                    Some(f) => V {
                        x: Self::gather(&mut bad, f, s0, valid, 2 * nc, 2 * c),
                        y: Self::gather(&mut bad, f, s0, valid, 2 * nc, 2 * c + 1),
                    },
                    None => V::zero(),
                };
                let moment = match inp.contact_moments {
                    Some(mm) => Self::gather(&mut bad, mm, s0, valid, nc, c),
                    None => F::zero(),
                };
                let p = match inp.contact_points {
                    Some(p) => {
                        let q = V {
                            x: Self::gather(&mut bad, p, s0, valid, 2 * nc, 2 * c),
                            y: Self::gather(&mut bad, p, s0, valid, 2 * nc, 2 * c + 1),
                        };
                        match inp.contact_point_frame {
                            PointFrame::Link => Self::world(sc, b, q),
                            PointFrame::World => q,
                        }
                    }
                    None => Self::world(sc, b, V::splat(ch.contact_points()[c])),
                };
                sc.d[b] = sc.d[b].sub(r);
                if b > 0 {
                    sc.m_own[b] = sc.m_own[b] - (p.sub(sc.j[b]).cross(r) + moment);
                }
            }
        }

        if sc.muscles_dirty || inp.muscle_forces.is_some() {
            sc.fm.fill(V::zero());
            sc.tm.fill(F::zero());
            sc.muscles_dirty = false;
        }
        let mut err = Ok(());
        if let Some(t) = inp.muscle_forces {
            let nm = ch.n_muscles();
            for (mi, mu) in ch.muscles().iter().enumerate() {
                let tension = Self::gather(&mut bad, t, s0, valid, nm, mi);
                if tension.0.iter().all(|&x| x == 0.0) {
                    continue;
                }
                sc.muscles_dirty = true;
                let pp = Self::world(sc, mu.proximal, V::splat(mu.proximal_point));
                let pd = Self::world(sc, mu.distal, V::splat(mu.distal_point));
                let dv = pp.sub(pd);
                let len = (dv.x * dv.x + dv.y * dv.y).sqrt();
                let mut scale = tension / len;
                for lane in 0..LANES {
                    // A lane with no tension adds nothing (as the scalar kernel skips it); one
                    // whose attachment points coincide is reported and adds nothing.
                    if tension.0[lane] == 0.0 {
                        scale.0[lane] = 0.0;
                    } else if len.0[lane] <= COINCIDENT_TOLERANCE {
                        scale.0[lane] = 0.0;
                        if err.is_ok() && lane < valid {
                            err = Err(Error::coincident_attachments(ch, s0 + lane, mi, len.0[lane]));
                        }
                    }
                }
                let f = dv.scale(scale);
                for k in mu.spanned_joints() {
                    sc.fm[k] = sc.fm[k].add(f);
                    sc.tm[k] += pd.sub(sc.j[k]).cross(f);
                }
            }
        }
        sc.bad = bad;
        err
    }

    /// The backward sums into the block's staging vectors, then every requested output
    /// written from them.
    #[inline(always)]
    fn write(&self, sc: &mut BlockScratch, o0: usize, valid: usize, out: &mut OutputsMut<'_>) {
        let n = self.chain.n_links();
        let l = &self.chain.lengths()[..=n];
        let BlockScratch { u, ac, d, m_own, prefix, fm, tm, tau: tau_st, phi: phi_st, .. } = &mut *sc;
        let (u, d, m_own, prefix, tau_st, phi_st) =
            (&u[..=n], &d[..=n], &m_own[..=n], &mut prefix[..=n], &mut tau_st[..=n], &mut phi_st[..=n]);
        // As in the scalar kernel: suffix sums for the distal form, prefix sums for the
        // proximal one.
        let total = match self.formulation {
            Formulation::Distal => {
                let mut tau = F::zero();
                let mut s_next = V::zero();
                for k in (1..=n).rev() {
                    tau += m_own[k] + u[k].cross(s_next) * l[k];
                    let s_k = s_next.add(d[k]);
                    tau_st[k] = tau;
                    phi_st[k] = V { x: -s_k.x, y: -s_k.y };
                    s_next = s_k;
                }
                s_next.add(d[0])
            }
            Formulation::Proximal => {
                let mut p = V::zero();
                for k in 0..=n {
                    p = p.add(d[k]);
                    prefix[k] = p;
                }
                let mut tau = m_own[n];
                tau_st[n] = tau;
                phi_st[n] = prefix[n - 1];
                for k in (1..n).rev() {
                    tau += m_own[k] - u[k].cross(prefix[k]) * l[k];
                    tau_st[k] = tau;
                    phi_st[k] = prefix[k - 1];
                }
                p
            }
        };
        let (fm, tm, tau_st, phi_st, ac) = (&fm[1..=n], &tm[1..=n], &tau_st[1..], &phi_st[1..], &ac[1..=n]);
        if let Some(b) = out.joint_torque.as_deref_mut() {
            scatter(b, o0, valid, n, |k| tau_st[k]);
        }
        if let Some(b) = out.muscle_torque.as_deref_mut() {
            scatter(b, o0, valid, n, |k| tm[k]);
        }
        if let Some(b) = out.residual_torque.as_deref_mut() {
            scatter(b, o0, valid, n, |k| tau_st[k] - tm[k]);
        }
        if let Some(b) = out.joint_force.as_deref_mut() {
            scatter2(b, o0, valid, n, |k| phi_st[k].add(fm[k]));
        }
        if let Some(b) = out.spanning_muscle_force.as_deref_mut() {
            scatter2(b, o0, valid, n, |k| fm[k]);
        }
        if let Some(b) = out.intersegmental_force.as_deref_mut() {
            scatter2(b, o0, valid, n, |k| phi_st[k]);
        }
        if let Some(b) = out.com_acceleration.as_deref_mut() {
            scatter2(b, o0, valid, n, |k| ac[k]);
        }
        if let Some(b) = out.force_residual.as_deref_mut() {
            for lane in 0..valid {
                b[2 * (o0 + lane)] = -total.x.0[lane];
                b[2 * (o0 + lane) + 1] = -total.y.0[lane];
            }
        }
    }
}

/// Write `value(k)` for `k < n` into the rows `o0..o0 + valid` of a row-major `· × n`
/// output, lane by lane.
#[inline(always)]
fn scatter(b: &mut [f64], o0: usize, valid: usize, n: usize, value: impl Fn(usize) -> F) {
    let rows = &mut b[o0 * n..][..valid * n];
    if valid == LANES {
        let (r0, rest) = rows.split_at_mut(n);
        let (r1, rest) = rest.split_at_mut(n);
        let (r2, r3) = rest.split_at_mut(n);
        for k in 0..n {
            let v = value(k).0;
            (r0[k], r1[k], r2[k], r3[k]) = (v[0], v[1], v[2], v[3]);
        }
    } else {
        for (lane, row) in rows.chunks_exact_mut(n).enumerate() {
            for (k, x) in row.iter_mut().enumerate() {
                *x = value(k).0[lane];
            }
        }
    }
}

/// [`scatter`] for 2-vectors: a row-major `· × n × 2` output.
#[inline(always)]
fn scatter2(b: &mut [f64], o0: usize, valid: usize, n: usize, value: impl Fn(usize) -> V) {
    let rows = &mut b[2 * o0 * n..][..2 * valid * n];
    if valid == LANES {
        let (r0, rest) = rows.split_at_mut(2 * n);
        let (r1, rest) = rest.split_at_mut(2 * n);
        let (r2, r3) = rest.split_at_mut(2 * n);
        for k in 0..n {
            let v = value(k);
            let (x, y) = (v.x.0, v.y.0);
            (r0[2 * k], r0[2 * k + 1]) = (x[0], y[0]);
            (r1[2 * k], r1[2 * k + 1]) = (x[1], y[1]);
            (r2[2 * k], r2[2 * k + 1]) = (x[2], y[2]);
            (r3[2 * k], r3[2 * k + 1]) = (x[3], y[3]);
        }
    } else {
        for (lane, row) in rows.chunks_exact_mut(2 * n).enumerate() {
            for (k, x) in row.chunks_exact_mut(2).enumerate() {
                let v = value(k);
                (x[0], x[1]) = (v.x.0[lane], v.y.0[lane]);
            }
        }
    }
}
