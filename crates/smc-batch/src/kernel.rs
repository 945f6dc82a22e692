//! The closed loop of one lane group: nominal drift, surface (eq. 9), reaching law (eq. 26–28),
//! equivalent control, truth plant with its uncertainty, and the RK4 step, each written as the
//! scalar path's operations in the scalar path's order (file and function named at each step).

use smc_core::PowerPlan;

use crate::lane::{Mask, PolyK, L};

/// `T::max_value() · T::default_epsilon()` of the scalar fast-norm tests.
pub(crate) const BIG: f64 = f64::MAX * f64::EPSILON;

/// `x^p` by the plan of `smc_core::FractionalPower` (its `eval`/`eval_other`, same operations).
#[derive(Clone, Copy, Debug)]
pub(crate) enum Pow {
    ThreeQuarters,
    Half,
    Quarter,
    Eighths(u8),
    One,
    Libm(f64),
}

impl Pow {
    pub(crate) fn new(alpha: f64) -> Self {
        match smc_core::FractionalPower::new(alpha).plan() {
            PowerPlan::One => Pow::One,
            PowerPlan::Libm => Pow::Libm(alpha),
            PowerPlan::Dyadic { mask: 1, .. } => Pow::Half,
            PowerPlan::Dyadic { mask: 2, .. } => Pow::Quarter,
            PowerPlan::Dyadic { mask: 3, .. } => Pow::ThreeQuarters,
            PowerPlan::Dyadic { mask, .. } => Pow::Eighths(mask),
        }
    }

    #[inline(always)]
    pub(crate) fn eval<const W: usize>(self, x: L<W>) -> L<W> {
        match self {
            Pow::ThreeQuarters => {
                let r1 = x.sqrt();
                r1 * r1.sqrt()
            }
            Pow::Half => x.sqrt(),
            Pow::Quarter => x.sqrt().sqrt(),
            Pow::Eighths(mask) => {
                let r1 = x.sqrt();
                let r2 = r1.sqrt();
                let r3 = r2.sqrt();
                let mut acc = r3;
                if mask & 1 != 0 {
                    acc = acc * r1;
                }
                if mask & 2 != 0 {
                    acc = acc * r2;
                }
                acc
            }
            Pow::One => x,
            Pow::Libm(p) => x.map(|v| v.powf(p)),
        }
    }
}

/// The ODE state of a lane group: `z = [z1; z2]` (n − m = 1) and the law's memory `[σ; κ̂]`.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Y<const W: usize, const M: usize> {
    pub z1: L<W>,
    pub z2: [L<W>; M],
    pub sg: [L<W>; M],
    pub kp: L<W>,
}

impl<const W: usize, const M: usize> Y<W, M> {
    /// `y + a k` component-wise (`yi + a * ki`, as `smc_integrate::Rk4`; fused with `F`).
    #[inline(always)]
    pub fn axpy<const F: bool>(&self, a: f64, k: &Self) -> Self {
        let a = L::splat(a);
        let mut r = *self;
        r.z1 = a.mad::<F>(k.z1, self.z1);
        r.kp = a.mad::<F>(k.kp, self.kp);
        for j in 0..M {
            r.z2[j] = a.mad::<F>(k.z2[j], self.z2[j]);
            r.sg[j] = a.mad::<F>(k.sg[j], self.sg[j]);
        }
        r
    }

    /// Per lane, `Σ (x − x)` over the components: +0 where every component is finite, NaN
    /// where one is not (`x − x` is +0 for finite x, NaN for ±∞ and NaN): which lanes are
    /// finite from two operations per component instead of a compare and a mask merge.
    #[inline(always)]
    #[allow(clippy::eq_op)] // x − x is the point: +0 or NaN
    pub fn finite_sum(&self) -> L<W> {
        let mut a = (self.z1 - self.z1) + (self.kp - self.kp);
        for j in 0..M {
            a = a + (self.z2[j] - self.z2[j]);
            a = a + (self.sg[j] - self.sg[j]);
        }
        a
    }

    /// Lane `i` as `(z, w)`.
    pub fn lane(&self, i: usize) -> ([f64; 4], [f64; 4]) {
        let mut z = [0.0; 4];
        let mut w = [0.0; 4];
        z[0] = self.z1.0[i];
        for j in 0..M {
            z[1 + j] = self.z2[j].0[i];
            w[j] = self.sg[j].0[i];
        }
        w[M] = self.kp.0[i];
        (z, w)
    }

    /// Sets lane `i` from `(z, w)`.
    pub fn set_lane(&mut self, i: usize, z: &[f64], w: &[f64]) {
        self.z1.0[i] = z[0];
        for j in 0..M {
            self.z2[j].0[i] = z[1 + j];
            self.sg[j].0[i] = w[j];
        }
        self.kp.0[i] = w[M];
    }
}

/// The kernel's constants, one copy per lane, held in memory once per block: an arithmetic
/// instruction then loads its constant operand itself, where a constant known to the compiler
/// would first be broadcast into a register (AVX2 has no broadcast operand), which at W = 8
/// costs an instruction per use and registers the stage body does not have. The same numbers
/// as `L::splat` of them: the same bits.
#[derive(Clone, Copy, Debug)]
pub(crate) struct K<const W: usize, const F: bool> {
    pub one: L<W>,
    pub m_one: L<W>,
    pub half: L<W>,
    pub big: L<W>,
    pub c02: L<W>,
    pub c03: L<W>,
    pub poly: PolyK<W>,
}

impl<const W: usize, const F: bool> K<W, F> {
    #[inline(always)]
    pub(crate) fn new() -> Self {
        Self {
            one: L::splat(1.0),
            m_one: L::splat(-1.0),
            half: L::splat(0.5),
            big: L::splat(BIG),
            c02: L::splat(0.2),
            c03: L::splat(0.3),
            poly: PolyK::new(),
        }
    }
}

/// What a plant contributes to a lane group: its nominal drift (the controller's model) and the
/// truth plant's drift and uncertainty.
pub(crate) trait LanePlant<const W: usize, const M: usize> {
    /// What the plant evaluates of t alone (`sin 2t`, `cos ωt`, ...): computed once per time
    /// for every chunk whose [`LanePlant::same_time_terms`] says they agree.
    type Tt: Copy;
    /// The time terms at `t`, with the scalar path's operations.
    fn time_terms<const F: bool>(&self, k: &K<W, F>, t: f64) -> Self::Tt;
    /// `self` and `o` give the same time terms at every t (same parameters, bit for bit).
    fn same_time_terms(&self, o: &Self) -> bool;
    /// `a(t, z) = A* z + B* f(t, z)` of the nominal model (`RegularFormModel::drift`).
    fn nominal_drift<const F: bool>(
        &self,
        k: &K<W, F>,
        tt: &Self::Tt,
        z1: L<W>,
        z2: &[L<W>; M],
    ) -> (L<W>, [L<W>; M]);
    /// The truth plant's drift; `nominal` is the nominal drift at the same (t, z) (reused
    /// when the truth parameters equal the nominal ones in every lane: same inputs, same
    /// operations, same bits).
    fn truth_drift<const F: bool>(
        &self,
        k: &K<W, F>,
        tt: &Self::Tt,
        z1: L<W>,
        z2: &[L<W>; M],
        nominal: (L<W>, [L<W>; M]),
    ) -> (L<W>, [L<W>; M]);
    /// The terms of `d` that depend on (t, z) alone.
    type Pre: Copy;
    /// [`LanePlant::Pre`] at (t, z): evaluated before the controller, so that the processor
    /// works on it while the controller's chain of square roots and divisions is in flight
    /// (independent operations in another order: the same bits).
    fn dist_pre<const F: bool>(
        &self,
        k: &K<W, F>,
        tt: &Self::Tt,
        z1: L<W>,
        z2: &[L<W>; M],
    ) -> Self::Pre;
    /// `d(t, z, u, s)` from `pre` ([`LanePlant::dist_pre`] at the same (t, z)); `ns = ‖s‖` as
    /// the law computed it (the disturbance's `‖s‖` is the same number:
    /// `smc_plant::disturbance::surface_norm_pow` and the law's `fast_norm` take the square
    /// root of the same sum of squares, or the same max-scaled `smc_core::norm`).
    fn disturbance<const F: bool>(
        &self,
        k: &K<W, F>,
        pre: &Self::Pre,
        z1: L<W>,
        z2: &[L<W>; M],
        u: &[L<W>; M],
        ns: L<W>,
    ) -> [L<W>; M];
}

/// The controller of eq. (26) over the paper's surface and law: the parameters every lane
/// group of a block shares, each held as one copy per lane (see [`K`]); a group's own column
/// 0 of the linear terms is passed to [`Ctl::eval`].
#[derive(Clone, Debug)]
pub(crate) struct Ctl<const W: usize, const M: usize> {
    /// Λ (n − m = 1: one column).
    pub lam: [L<W>; M],
    pub alpha: L<W>,
    /// α − 1.
    pub alpha_m1: L<W>,
    pub pow: Pow,
    pub eps: L<W>,
    pub eps_factor: L<W>,
    pub paper_form: bool,
    pub k1: L<W>,
    /// −k2.
    pub mk2: L<W>,
    pub k3: L<W>,
    pub two_delta: L<W>,
    pub qbn: L<W>,
    pub plain: bool,
    pub dead_zone: L<W>,
    /// The leakage rate is > 0.
    pub leaky: bool,
    pub leakage: L<W>,
    pub leak_target: L<W>,
    pub kappa_max: L<W>,
    /// `(QB*)⁻¹` row-major, `None` for the identity.
    pub qb_inv: Option<[[L<W>; M]; M]>,
}

/// One evaluation of the controller (and what the plant needs of it).
pub(crate) struct CtlOut<const W: usize, const M: usize> {
    pub u: [L<W>; M],
    pub s: [L<W>; M],
    pub dsg: [L<W>; M],
    pub dkp: L<W>,
    pub ns: L<W>,
    pub drift: (L<W>, [L<W>; M]),
}

impl<const W: usize, const M: usize> Ctl<W, M> {
    /// `s` and the drift part of `ṡ` (`NonlinearSurface::value_and_rate_body`, n − m = 1) from
    /// the linear terms and the radial split of z1; `FAST`: `Radial::of` took its fast split
    /// in every lane, so `some` is set in every lane and the selects on it are left out (a
    /// select on an all-set mask is its first operand: the same bits).
    #[inline(always)]
    #[allow(clippy::type_complexity)]
    fn surface<const FAST: bool, const F: bool>(
        &self,
        mut s: [L<W>; M],
        mut sd: [L<W>; M],
        a1: L<W>,
        (some, ra, unit, f): (Mask<W>, L<W>, L<W>, L<W>),
    ) -> ([L<W>; M], [L<W>; M]) {
        let zero = L::splat(0.0);
        // add_nonlinear_value: s += (‖z1‖^α ẑ) Λ where that coefficient is nonzero
        let c = ra * unit;
        let add = if FAST {
            c.ne(zero)
        } else {
            some.and(c.ne(zero))
        };
        for i in 0..M {
            s[i] = add.select(c.mad::<F>(self.lam[i], s[i]), s[i]);
        }
        // the rate through ∂ψ/∂z1 (exact or paper form)
        let w = if self.paper_form {
            (self.alpha * f) * a1
        } else if FAST {
            // (0 + x = x but for the sign of a zero, which Fast does not keep)
            let proj = if F { unit * a1 } else { zero + unit * a1 };
            f * (self.alpha_m1 * unit).mad::<F>(proj, a1)
        } else {
            let proj = some.select(zero + unit * a1, zero);
            let uj = some.select(unit, zero);
            f * (self.alpha_m1 * uj).mad::<F>(proj, a1)
        };
        let addw = w.ne(zero);
        for i in 0..M {
            sd[i] = addw.select(w.mad::<F>(self.lam[i], sd[i]), sd[i]);
        }
        (s, sd)
    }

    /// `SlidingModeController::compute_into` with `NonlinearSurface::value_and_rate_body`
    /// (n − m = 1) and `PaperAsta::eval`; `lin0` is the group's column 0 of the linear terms.
    #[inline(always)]
    pub fn eval<P: LanePlant<W, M>, const F: bool>(
        &self,
        lin0: &[L<W>; M],
        k: &K<W, F>,
        p: &P,
        tt: &P::Tt,
        y: &Y<W, M>,
    ) -> CtlOut<W, M> {
        let (z1, z2) = (y.z1, &y.z2);
        let one = k.one;
        // first the long chains of z1 alone (1/‖z1‖ and the square roots of ‖z1‖^α), so that
        // they are in flight while the rest is evaluated
        let r = z1.abs();
        let inv = one / r;
        let pa = self.pow.eval(r);
        let drift = p.nominal_drift(k, tt, z1, z2);
        let (a1, a2) = (drift.0, &drift.1);
        let zero = L::splat(0.0);
        // linear_terms: s_i = lin_i0 z_0 + Σ_j≥1 lin_ij z_j (lin_ij = δ for the z2 columns)
        let mut s = [zero; M];
        let mut sd = [zero; M];
        for i in 0..M {
            if F {
                // Fast leaves out the products by the identity block's ones and zeros
                s[i] = lin0[i].mad::<F>(z1, z2[i]);
                sd[i] = lin0[i].mad::<F>(a1, a2[i]);
                continue;
            }
            let mut a = lin0[i] * z1;
            let mut b = lin0[i] * a1;
            for j in 0..M {
                let c = if i == j { one } else { zero };
                a = a + c * z2[j];
                b = b + c * a2[j];
            }
            s[i] = a;
            sd[i] = b;
        }
        // Radial::of for one coordinate: fast split, max-scaled split, or None (z1 = 0, NaN)
        let big = k.big;
        let (s, sd) = if (r * big).ge(one).all() && r.le(big).all() {
            let ra = pa;
            let f = r.gt(self.eps).select(ra * inv, self.eps_factor);
            self.surface::<true, F>(s, sd, a1, (Mask([!0; W]), ra, z1 * inv, f))
        } else {
            let fast = (r * big).ge(one).and(r.le(big));
            let some = r.gt(zero);
            let yq = z1 / r;
            let rho = fast.select(one, (zero + yq * yq).sqrt());
            let prho = self.pow.eval(rho);
            let ra = some.select(rho.eq(one).select(pa, pa * prho), zero);
            let unit = some.select(fast.select(z1 * inv, (z1 / r) / rho), zero);
            let nr = r * rho;
            let f = some
                .and(nr.gt(self.eps))
                .select(fast.select(ra * inv, ra / nr), self.eps_factor);
            self.surface::<false, F>(s, sd, a1, (some, ra, unit, f))
        };
        // PaperAsta::eval with unit_vector_sta_kernel
        let kappa = y.kp;
        let g = self.qbn.mad::<F>(kappa, self.k1);
        let mut ss = zero;
        for i in 0..M {
            ss = s[i].mad::<F>(s[i], ss);
        }
        let ns = if ss.finite().all() && (ss * big).ge(one).all() {
            ss.sqrt()
        } else {
            let fastn = ss.finite().and((ss * big).ge(one));
            let mut ns = ss.sqrt();
            for l in 0..W {
                if !fastn.get(l) {
                    let mut v = [0.0; M];
                    for i in 0..M {
                        v[i] = s[i].0[l];
                    }
                    ns.0[l] = smc_core::norm(&v);
                }
            }
            ns
        };
        let nz = ns.eq(zero);
        let rs = ns.sqrt();
        let inv_rs = one / rs;
        let mut rr = [zero; M];
        let mut dsg = [zero; M];
        let (k3, mk2) = (self.k3, self.mk2);
        let rs = if nz.any() {
            for i in 0..M {
                let si = s[i];
                rr[i] = nz.select(k3 * si - y.sg[i], (g * (si * inv_rs) + k3 * si) - y.sg[i]);
                dsg[i] = nz.select(zero, mk2 * (si / ns));
            }
            nz.select(ns, rs)
        } else {
            // no lane has s = 0 (the common case): every select above takes its second operand
            for i in 0..M {
                let si = s[i];
                rr[i] = g.mad::<F>(si * inv_rs, k3 * si) - y.sg[i];
                dsg[i] = mk2 * (si / ns);
            }
            rs
        };
        let mut rate = (self.qbn * rs) / self.two_delta;
        if !self.plain {
            rate = ns.lt(self.dead_zone).select(zero, rate);
            if self.leaky {
                rate = rate - self.leakage * (kappa - self.leak_target);
            }
        }
        let at_max = kappa.ge(self.kappa_max);
        if at_max.any() {
            rate = at_max.and(rate.gt(zero)).select(zero, rate);
        }
        // u = −(QB*)⁻¹ (ṡ_drift + r)
        let mut u = [zero; M];
        match &self.qb_inv {
            None => {
                for i in 0..M {
                    u[i] = -(sd[i] + rr[i]);
                }
            }
            Some(q) => {
                for i in 0..M {
                    let mut acc = zero;
                    for j in 0..M {
                        acc = acc + q[i][j] * (sd[j] + rr[j]);
                    }
                    u[i] = -acc;
                }
            }
        }
        CtlOut {
            u,
            s,
            dsg,
            dkp: rate,
            ns,
            drift,
        }
    }

    /// `PaperAsta::project`: `κ̂ ← κ̂_max` where `κ̂ > κ̂_max`.
    #[inline(always)]
    pub fn project(&self, y: &mut Y<W, M>) {
        let km = self.kappa_max;
        y.kp = y.kp.gt(km).select(km, y.kp);
    }

    /// The closed-loop right-hand side (`ClosedLoop::rhs`: controller, then
    /// `UncertainPlant::rhs` with `B* = [0; I]`), and the controller's `u` and `s` on the way
    /// (a grid sample at this (t, y) is theirs).
    #[inline(always)]
    #[allow(clippy::type_complexity)]
    pub fn rhs<P: LanePlant<W, M>, const F: bool>(
        &self,
        lin0: &[L<W>; M],
        k: &K<W, F>,
        p: &P,
        tt: &P::Tt,
        y: &Y<W, M>,
    ) -> (Y<W, M>, [L<W>; M], [L<W>; M]) {
        let pre = p.dist_pre(k, tt, y.z1, &y.z2);
        let o = self.eval(lin0, k, p, tt, y);
        let (dz1, mut dz2) = p.truth_drift(k, tt, y.z1, &y.z2, o.drift);
        let d = p.disturbance(k, &pre, y.z1, &y.z2, &o.u, o.ns);
        for j in 0..M {
            dz2[j] = dz2[j] + (o.u[j] + d[j]);
        }
        let dy = Y {
            z1: dz1,
            z2: dz2,
            sg: o.dsg,
            kp: o.dkp,
        };
        (dy, o.u, o.s)
    }
}

/// Per-lane time factor of a time-scaled disturbance (`smc_plant::TimeScaled`: d(k t, ·)).
#[derive(Clone, Copy, Debug)]
pub(crate) enum TimeScale<const W: usize> {
    /// The same k in every lane (1 for an unscaled disturbance: `1·t = t` exactly).
    Uniform(f64),
    /// One k per lane.
    PerLane(L<W>),
}

impl<const W: usize> TimeScale<W> {
    pub(crate) fn of(k: [f64; W]) -> Self {
        if k.iter().all(|&x| x.to_bits() == k[0].to_bits()) {
            TimeScale::Uniform(k[0])
        } else {
            TimeScale::PerLane(L(k))
        }
    }
}

/// The power p of `‖s‖^p` in the Lorenz uncertainty (`surface_norm_pow`), its special cases
/// decided once per group instead of at every evaluation.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) enum SPow {
    /// p = 0: the factor is 1.
    Zero,
    /// p = 1/2: `√‖s‖`.
    Half,
    /// p = 1: `‖s‖`.
    One,
    /// Any other p: `powf`.
    Other(f64),
}

impl SPow {
    pub(crate) fn new(p: f64) -> Self {
        if p == 0.0 {
            SPow::Zero
        } else if p == 0.5 {
            SPow::Half
        } else if p == 1.0 {
            SPow::One
        } else {
            SPow::Other(p)
        }
    }
}

/// Lorenz, eq. (41)–(42), with the paper's uncertainty (`smc_plant::systems::lorenz`).
#[derive(Clone, Debug)]
pub(crate) struct LorenzLanes<const W: usize> {
    /// Nominal `[a, −a, b, −c]`, one copy per lane.
    pub nom_l: [L<W>; 4],
    /// Truth `[a, −a, b, −c]` per lane.
    pub tru: [L<W>; 4],
    pub same_model: bool,
    /// `(s_power, scale, G)` per lane; None: no uncertainty (`NoDisturbance`).
    pub unc: Option<(SPow, L<W>, [[L<W>; 2]; 2])>,
    pub ts: TimeScale<W>,
    /// Per-lane `sin`/`cos` by the vectorised polynomial instead of libm ([`crate::LaneMath`]).
    pub poly: bool,
}

/// `add_a_z` of `RegularFormModel::drift` for the Lorenz A* and f = [−z1 z3, z1 z2];
/// `p = [a, −a, b, −c]`.
#[inline(always)]
fn lorenz_drift<const W: usize, const F: bool>(
    k: &K<W, F>,
    p: &[L<W>; 4],
    z: [L<W>; 3],
) -> (L<W>, [L<W>; 2]) {
    let zero = L::splat(0.0);
    let [a, na, b, nc] = *p;
    let f0 = -z[0] * z[2];
    let f1 = z[0] * z[1];
    if F {
        // Fast leaves out the products by A*'s structural zeros and −1
        let o0 = a.mad::<F>(z[1], na * z[0]);
        let o1 = b.mad::<F>(z[0], f0) - z[1];
        let o2 = nc.mad::<F>(z[2], f1);
        return (o0, [o1, o2]);
    }
    let o0 = ((zero + na * z[0]) + a * z[1]) + zero * z[2];
    let o1 = ((f0 + b * z[0]) + k.m_one * z[1]) + zero * z[2];
    let o2 = ((f1 + zero * z[0]) + zero * z[1]) + nc * z[2];
    (o0, [o1, o2])
}

impl<const W: usize> LanePlant<W, 2> for LorenzLanes<W> {
    /// `(sin 2t', t'/6)` of φ with t' = k t (zeros without uncertainty).
    type Tt = (L<W>, L<W>);
    #[inline(always)]
    fn time_terms<const F: bool>(&self, k: &K<W, F>, t: f64) -> (L<W>, L<W>) {
        if self.unc.is_none() {
            return (L::splat(0.0), L::splat(0.0));
        }
        match self.ts {
            TimeScale::Uniform(kt) => {
                let tt = kt * t;
                (L::splat((2.0 * tt).sin()), L::splat(tt / 6.0))
            }
            TimeScale::PerLane(kt) => {
                let tt = kt * L::splat(t);
                (
                    lane_sin(k, L::splat(2.0) * tt, self.poly),
                    tt / L::splat(6.0),
                )
            }
        }
    }
    fn same_time_terms(&self, o: &Self) -> bool {
        match (&self.unc, &o.unc) {
            (None, None) => true,
            (Some(_), Some(_)) => match (self.ts, o.ts) {
                (TimeScale::Uniform(a), TimeScale::Uniform(b)) => a.to_bits() == b.to_bits(),
                _ => false,
            },
            _ => false,
        }
    }
    #[inline(always)]
    fn nominal_drift<const F: bool>(
        &self,
        k: &K<W, F>,
        _tt: &Self::Tt,
        z1: L<W>,
        z2: &[L<W>; 2],
    ) -> (L<W>, [L<W>; 2]) {
        lorenz_drift(k, &self.nom_l, [z1, z2[0], z2[1]])
    }
    #[inline(always)]
    fn truth_drift<const F: bool>(
        &self,
        k: &K<W, F>,
        _tt: &Self::Tt,
        z1: L<W>,
        z2: &[L<W>; 2],
        nominal: (L<W>, [L<W>; 2]),
    ) -> (L<W>, [L<W>; 2]) {
        if self.same_model {
            nominal
        } else {
            lorenz_drift(k, &self.tru, [z1, z2[0], z2[1]])
        }
    }
    /// φ(t', z) with t' = k t (zeros without uncertainty).
    type Pre = [L<W>; 2];
    #[inline(always)]
    fn dist_pre<const F: bool>(
        &self,
        k: &K<W, F>,
        tt: &Self::Tt,
        z1: L<W>,
        z2: &[L<W>; 2],
    ) -> [L<W>; 2] {
        if self.unc.is_none() {
            return [L::splat(0.0); 2];
        }
        let (s2t, t6) = *tt;
        let (x1, x2, x3) = (z1, z2[0], z2[1]);
        let half = k.half * x1 * x1;
        let cos = lane_cos(k, x1, self.poly);
        if F {
            let phi0 = k.c02.mad::<F>(x2, s2t.mad::<F>(x1, half));
            let phi0 = s2t.mad::<F>(s2t, (phi0 + x3) + t6);
            let phi1 = (k.half * x2).mad::<F>(x3, k.c03.mad::<F>(cos, half));
            return [phi0, phi1];
        }
        let phi0 = half + s2t * x1 + k.c02 * x2 + x3 + t6 + s2t * s2t;
        let phi1 = half + k.c03 * cos + k.half * x2 * x3;
        [phi0, phi1]
    }
    #[inline(always)]
    fn disturbance<const F: bool>(
        &self,
        k: &K<W, F>,
        pre: &[L<W>; 2],
        _z1: L<W>,
        _z2: &[L<W>; 2],
        u: &[L<W>; 2],
        ns: L<W>,
    ) -> [L<W>; 2] {
        let zero = L::splat(0.0);
        let Some((p, scale, g)) = &self.unc else {
            return [zero; 2];
        };
        // surface_norm_pow(s, p)
        let kp = match *p {
            SPow::Zero => k.one,
            SPow::Half => ns.eq(zero).select(zero, ns.sqrt()),
            SPow::One => ns.eq(zero).select(zero, ns),
            SPow::Other(p) => ns.eq(zero).select(zero, ns.map(|r| r.powf(p))),
        };
        let [phi0, phi1] = *pre;
        let sk = *scale * kp;
        [
            g[0][1].mad::<F>(u[1], g[0][0].mad::<F>(u[0], sk * phi0)),
            g[1][1].mad::<F>(u[1], g[1][0].mad::<F>(u[0], sk * phi1)),
        ]
    }
}

/// Duffing–Holmes, eq. (39)–(40), with the paper's uncertainty (`smc_plant::systems::duffing`).
#[derive(Clone, Debug)]
pub(crate) struct DuffingLanes<const W: usize> {
    /// Nominal c1, c2, l, ω.
    pub nom: [f64; 4],
    /// Truth c1, c2, l, ω per lane.
    pub tru: [L<W>; 4],
    pub same_model: bool,
    /// Truth ω the same in every lane (one `cos(ω t)` per group).
    pub omega_uniform: bool,
    /// `(A, ν, k_s, k_p, g)`, A, k_s, k_p, g per lane; None: no uncertainty.
    pub unc: Option<(L<W>, f64, L<W>, L<W>, L<W>)>,
    pub ts: TimeScale<W>,
    /// Per-lane `sin`/`cos` by the vectorised polynomial instead of libm ([`crate::LaneMath`]).
    pub poly: bool,
}

/// Per-lane `sin` by libm or, with `poly`, by the vectorised polynomial.
#[inline(always)]
fn lane_sin<const W: usize, const F: bool>(k: &K<W, F>, x: L<W>, poly: bool) -> L<W> {
    if poly {
        x.sin_cos_poly_with::<F>(false, &k.poly)
    } else {
        x.map(f64::sin)
    }
}

/// Per-lane `cos` by libm or, with `poly`, by the vectorised polynomial.
#[inline(always)]
fn lane_cos<const W: usize, const F: bool>(k: &K<W, F>, x: L<W>, poly: bool) -> L<W> {
    if poly {
        x.sin_cos_poly_with::<F>(true, &k.poly)
    } else {
        x.map(f64::cos)
    }
}

/// `RegularFormModel::drift` for the Duffing A* and f = −z1³ + l cos(ω t) (`lcos` = l cos ωt).
#[inline(always)]
fn duffing_drift<const W: usize, const F: bool>(
    k: &K<W, F>,
    c1: L<W>,
    c2: L<W>,
    lcos: L<W>,
    z1: L<W>,
    z2: L<W>,
) -> (L<W>, [L<W>; 1]) {
    let zero = L::splat(0.0);
    if F {
        // Fast leaves out the products by A*'s structural zero and one
        let f = (-(z1 * z1)).mad::<F>(z1, lcos);
        let o1 = (-c2).mad::<F>(z2, (-c1).mad::<F>(z1, f));
        return (z2, [o1]);
    }
    let f = -(z1 * z1 * z1) + lcos;
    let o0 = (zero + zero * z1) + k.one * z2;
    let o1 = (f + (-c1) * z1) + (-c2) * z2;
    (o0, [o1])
}

impl<const W: usize> LanePlant<W, 1> for DuffingLanes<W> {
    /// `(l cos ωt` of the nominal model, `cos ωt` of the truth plant, `cos(ν k t)` of d).
    type Tt = (L<W>, L<W>, L<W>);
    #[inline(always)]
    fn time_terms<const F: bool>(&self, k: &K<W, F>, t: f64) -> Self::Tt {
        let zero = L::splat(0.0);
        let [_, _, l, om] = self.nom;
        let lcos = L::splat(l * (om * t).cos());
        let tcos = if self.same_model {
            zero
        } else if self.omega_uniform {
            L::splat((self.tru[3].0[0] * t).cos())
        } else {
            lane_cos(k, self.tru[3] * L::splat(t), self.poly)
        };
        let dcos = match &self.unc {
            None => zero,
            Some((_, nu, ..)) => match self.ts {
                TimeScale::Uniform(kt) => L::splat((nu * (kt * t)).cos()),
                TimeScale::PerLane(kt) => {
                    lane_cos(k, L::splat(*nu) * (kt * L::splat(t)), self.poly)
                }
            },
        };
        (lcos, tcos, dcos)
    }
    fn same_time_terms(&self, o: &Self) -> bool {
        let truth = self.same_model == o.same_model
            && (self.same_model
                || (self.omega_uniform
                    && o.omega_uniform
                    && self.tru[3].0[0].to_bits() == o.tru[3].0[0].to_bits()));
        let dist = match (&self.unc, &o.unc) {
            (None, None) => true,
            (Some(a), Some(b)) => {
                a.1.to_bits() == b.1.to_bits()
                    && match (self.ts, o.ts) {
                        (TimeScale::Uniform(x), TimeScale::Uniform(y)) => {
                            x.to_bits() == y.to_bits()
                        }
                        _ => false,
                    }
            }
            _ => false,
        };
        truth && dist
    }
    #[inline(always)]
    fn nominal_drift<const F: bool>(
        &self,
        k: &K<W, F>,
        tt: &Self::Tt,
        z1: L<W>,
        z2: &[L<W>; 1],
    ) -> (L<W>, [L<W>; 1]) {
        let [c1, c2, _, _] = self.nom;
        duffing_drift(k, L::splat(c1), L::splat(c2), tt.0, z1, z2[0])
    }
    #[inline(always)]
    fn truth_drift<const F: bool>(
        &self,
        k: &K<W, F>,
        tt: &Self::Tt,
        z1: L<W>,
        z2: &[L<W>; 1],
        nominal: (L<W>, [L<W>; 1]),
    ) -> (L<W>, [L<W>; 1]) {
        if self.same_model {
            return nominal;
        }
        let [c1, c2, l, _] = self.tru;
        duffing_drift(k, c1, c2, l * tt.1, z1, z2[0])
    }
    /// `A cos(ν t') + k_s sin z1 + k_p z1 z2` (zero without uncertainty).
    type Pre = L<W>;
    #[inline(always)]
    fn dist_pre<const F: bool>(
        &self,
        k: &K<W, F>,
        tt: &Self::Tt,
        z1: L<W>,
        z2: &[L<W>; 1],
    ) -> L<W> {
        let Some((amp, _, ks, kp, _)) = &self.unc else {
            return L::splat(0.0);
        };
        let cos = tt.2;
        let sin = lane_sin(k, z1, self.poly);
        (*kp * z1).mad::<F>(z2[0], ks.mad::<F>(sin, *amp * cos))
    }
    #[inline(always)]
    fn disturbance<const F: bool>(
        &self,
        _k: &K<W, F>,
        pre: &L<W>,
        _z1: L<W>,
        _z2: &[L<W>; 1],
        u: &[L<W>; 1],
        _ns: L<W>,
    ) -> [L<W>; 1] {
        let Some((.., g)) = &self.unc else {
            return [L::splat(0.0)];
        };
        // ((A cos + k_s sin z1) + k_p z1 z2) + g u: the scalar sum's left-to-right order
        [g.mad::<F>(u[0], *pre)]
    }
}

#[cfg(test)]
mod tests {
    use super::{L, Y};

    #[test]
    fn finite_sum_is_zero_exactly_in_the_lanes_whose_every_component_is_finite() {
        let v = [
            0.0,
            -0.0,
            1e308,
            -5e-324,
            f64::INFINITY,
            f64::NEG_INFINITY,
            f64::NAN,
            3.0,
        ];
        // each special value in each component in turn; the other lanes finite
        for comp in 0..6 {
            for (l, &x) in v.iter().enumerate() {
                let mut y = Y::<8, 2> {
                    z1: L([1.0; 8]),
                    z2: [L([-2.0; 8]), L([0.5; 8])],
                    sg: [L([0.0; 8]), L([-0.0; 8])],
                    kp: L([1e300; 8]),
                };
                let c = match comp {
                    0 => &mut y.z1,
                    1 => &mut y.z2[0],
                    2 => &mut y.z2[1],
                    3 => &mut y.sg[0],
                    4 => &mut y.sg[1],
                    _ => &mut y.kp,
                };
                c.0[l] = x;
                let f = y.finite_sum();
                for i in 0..8 {
                    let finite = i != l || x.is_finite();
                    assert_eq!(f.0[i] == 0.0, finite, "component {comp}, lane {i}, x = {x}");
                    if finite {
                        assert_eq!(f.0[i].to_bits(), 0, "+0 exactly");
                    }
                }
            }
        }
    }
}
