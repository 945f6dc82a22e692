//! The closed loop of one lane group: nominal drift, surface (eq. 9), reaching law (eq. 26–28),
//! equivalent control, truth plant with its uncertainty, and the RK4 step, each written as the
//! scalar path's operations in the scalar path's order (file and function named at each step).

use smc_core::PowerPlan;

use crate::lane::{Mask, L};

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
    /// `y + a k` component-wise (`yi + a * ki`, as `smc_integrate::Rk4`).
    #[inline(always)]
    pub fn axpy(&self, a: f64, k: &Self) -> Self {
        let a = L::splat(a);
        let mut r = *self;
        r.z1 = self.z1 + a * k.z1;
        r.kp = self.kp + a * k.kp;
        for j in 0..M {
            r.z2[j] = self.z2[j] + a * k.z2[j];
            r.sg[j] = self.sg[j] + a * k.sg[j];
        }
        r
    }

    /// Lanes whose every component is finite.
    #[inline(always)]
    pub fn finite(&self) -> Mask<W> {
        let mut m = self.z1.finite().and(self.kp.finite());
        for j in 0..M {
            m = m.and(self.z2[j].finite()).and(self.sg[j].finite());
        }
        m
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

/// What a plant contributes to a lane group: its nominal drift (the controller's model) and the
/// truth plant's drift and uncertainty.
pub(crate) trait LanePlant<const W: usize, const M: usize> {
    /// What the plant evaluates of t alone (`sin 2t`, `cos ωt`, ...): computed once per time
    /// for every chunk whose [`LanePlant::same_time_terms`] says they agree.
    type Tt: Copy;
    /// The time terms at `t`, with the scalar path's operations.
    fn time_terms(&self, t: f64) -> Self::Tt;
    /// `self` and `o` give the same time terms at every t (same parameters, bit for bit).
    fn same_time_terms(&self, o: &Self) -> bool;
    /// `a(t, z) = A* z + B* f(t, z)` of the nominal model (`RegularFormModel::drift`).
    fn nominal_drift(&self, tt: &Self::Tt, z1: L<W>, z2: &[L<W>; M]) -> (L<W>, [L<W>; M]);
    /// The truth plant's drift; `nominal` is the nominal drift at the same (t, z) (reused
    /// when the truth parameters equal the nominal ones in every lane: same inputs, same
    /// operations, same bits).
    fn truth_drift(
        &self,
        tt: &Self::Tt,
        z1: L<W>,
        z2: &[L<W>; M],
        nominal: (L<W>, [L<W>; M]),
    ) -> (L<W>, [L<W>; M]);
    /// `d(t, z, u, s)`; `ns = ‖s‖` as the law computed it (the disturbance's `‖s‖` is the
    /// same number: `smc_plant::disturbance::surface_norm_pow` and the law's `fast_norm` take
    /// the square root of the same sum of squares, or the same max-scaled `smc_core::norm`).
    fn disturbance(
        &self,
        tt: &Self::Tt,
        z1: L<W>,
        z2: &[L<W>; M],
        u: &[L<W>; M],
        ns: L<W>,
    ) -> [L<W>; M];
}

/// The controller of eq. (26) over the paper's surface and law, per lane group.
#[derive(Clone, Debug)]
pub(crate) struct Ctl<const W: usize, const M: usize> {
    /// Column 0 of `[Υ + ‖z1(0)‖Γ  I]` (per lane: ‖z1(0)‖ is the lane's).
    pub lin0: [L<W>; M],
    /// Λ (n − m = 1: one column).
    pub lam: [f64; M],
    pub alpha: f64,
    pub pow: Pow,
    pub eps: f64,
    pub eps_factor: f64,
    pub paper_form: bool,
    pub k1: f64,
    pub k2: f64,
    pub k3: f64,
    pub two_delta: f64,
    pub qbn: f64,
    pub plain: bool,
    pub dead_zone: f64,
    pub leakage: f64,
    pub leak_target: f64,
    pub kappa_max: f64,
    /// `(QB*)⁻¹` row-major, `None` for the identity.
    pub qb_inv: Option<[[f64; M]; M]>,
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
    /// `SlidingModeController::compute_into` with `NonlinearSurface::value_and_rate_body`
    /// (n − m = 1) and `PaperAsta::eval`.
    #[inline(always)]
    pub fn eval<P: LanePlant<W, M>>(&self, p: &P, tt: &P::Tt, y: &Y<W, M>) -> CtlOut<W, M> {
        let (z1, z2) = (y.z1, &y.z2);
        let drift = p.nominal_drift(tt, z1, z2);
        let (a1, a2) = (drift.0, &drift.1);
        let zero = L::splat(0.0);
        let one = L::splat(1.0);
        // linear_terms: s_i = lin_i0 z_0 + Σ_j≥1 lin_ij z_j (lin_ij = δ for the z2 columns)
        let mut s = [zero; M];
        let mut sd = [zero; M];
        for i in 0..M {
            let mut a = self.lin0[i] * z1;
            let mut b = self.lin0[i] * a1;
            for j in 0..M {
                let c = L::splat(if i == j { 1.0 } else { 0.0 });
                a = a + c * z2[j];
                b = b + c * a2[j];
            }
            s[i] = a;
            sd[i] = b;
        }
        // Radial::of for one coordinate: fast split, max-scaled split, or None (z1 = 0, NaN)
        let r = z1.abs();
        let big = L::splat(BIG);
        let fast = (r * big).ge(one).and(r.le(big));
        let (some, ra, unit, f) = if fast.all() {
            let inv = one / r;
            let ra = self.pow.eval(r);
            let f = r
                .gt(L::splat(self.eps))
                .select(ra * inv, L::splat(self.eps_factor));
            (fast, ra, z1 * inv, f)
        } else {
            let some = r.gt(zero);
            let yq = z1 / r;
            let rho = fast.select(one, (zero + yq * yq).sqrt());
            let inv = one / r;
            let pa = self.pow.eval(r);
            let prho = self.pow.eval(rho);
            let ra = some.select(rho.eq(one).select(pa, pa * prho), zero);
            let unit = some.select(fast.select(z1 * inv, (z1 / r) / rho), zero);
            let nr = r * rho;
            let f = some
                .and(nr.gt(L::splat(self.eps)))
                .select(fast.select(ra * inv, ra / nr), L::splat(self.eps_factor));
            (some, ra, unit, f)
        };
        // add_nonlinear_value: s += (‖z1‖^α ẑ) Λ where that coefficient is nonzero
        let c = ra * unit;
        let add = some.and(c.ne(zero));
        for i in 0..M {
            s[i] = add.select(s[i] + c * L::splat(self.lam[i]), s[i]);
        }
        // the rate through ∂ψ/∂z1 (exact or paper form)
        let w = if self.paper_form {
            (L::splat(self.alpha) * f) * a1
        } else {
            let proj = some.select(zero + unit * a1, zero);
            let uj = some.select(unit, zero);
            f * (a1 + (L::splat(self.alpha - 1.0) * uj) * proj)
        };
        let addw = w.ne(zero);
        for i in 0..M {
            sd[i] = addw.select(sd[i] + w * L::splat(self.lam[i]), sd[i]);
        }
        // PaperAsta::eval with unit_vector_sta_kernel
        let kappa = y.kp;
        let g = L::splat(self.k1) + L::splat(self.qbn) * kappa;
        let mut ss = zero;
        for i in 0..M {
            ss = ss + s[i] * s[i];
        }
        let fastn = ss.finite().and((ss * big).ge(one));
        let ns = if fastn.all() {
            ss.sqrt()
        } else {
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
        let k3 = L::splat(self.k3);
        let mk2 = L::splat(-self.k2);
        for i in 0..M {
            let si = s[i];
            rr[i] = nz.select(k3 * si - y.sg[i], (g * (si * inv_rs) + k3 * si) - y.sg[i]);
            dsg[i] = nz.select(zero, mk2 * (si / ns));
        }
        let rs = nz.select(ns, rs);
        let mut rate = (L::splat(self.qbn) * rs) / L::splat(self.two_delta);
        if !self.plain {
            rate = ns.lt(L::splat(self.dead_zone)).select(zero, rate);
            if self.leakage > 0.0 {
                rate = rate - L::splat(self.leakage) * (kappa - L::splat(self.leak_target));
            }
        }
        rate = kappa
            .ge(L::splat(self.kappa_max))
            .and(rate.gt(zero))
            .select(zero, rate);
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
                        acc = acc + L::splat(q[i][j]) * (sd[j] + rr[j]);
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
        let km = L::splat(self.kappa_max);
        y.kp = y.kp.gt(km).select(km, y.kp);
    }

    /// The closed-loop right-hand side (`ClosedLoop::rhs`: controller, then
    /// `UncertainPlant::rhs` with `B* = [0; I]`).
    #[inline(always)]
    pub fn rhs<P: LanePlant<W, M>>(&self, p: &P, tt: &P::Tt, y: &Y<W, M>) -> Y<W, M> {
        let o = self.eval(p, tt, y);
        let (dz1, mut dz2) = p.truth_drift(tt, y.z1, &y.z2, o.drift);
        let d = p.disturbance(tt, y.z1, &y.z2, &o.u, o.ns);
        for j in 0..M {
            dz2[j] = dz2[j] + (o.u[j] + d[j]);
        }
        Y {
            z1: dz1,
            z2: dz2,
            sg: o.dsg,
            kp: o.dkp,
        }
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

/// Lorenz, eq. (41)–(42), with the paper's uncertainty (`smc_plant::systems::lorenz`).
#[derive(Clone, Debug)]
pub(crate) struct LorenzLanes<const W: usize> {
    /// Nominal a, b, c.
    pub nom: [f64; 3],
    /// Truth a, b, c per lane.
    pub tru: [L<W>; 3],
    pub same_model: bool,
    /// `(s_power, scale, G)` per lane; None: no uncertainty (`NoDisturbance`).
    pub unc: Option<(f64, L<W>, [[L<W>; 2]; 2])>,
    pub ts: TimeScale<W>,
    /// Per-lane `sin`/`cos` by the vectorised polynomial instead of libm ([`crate::LaneMath`]).
    pub poly: bool,
}

/// `add_a_z` of `RegularFormModel::drift` for the Lorenz A* and f = [−z1 z3, z1 z2].
#[inline(always)]
fn lorenz_drift<const W: usize>(a: L<W>, b: L<W>, c: L<W>, z: [L<W>; 3]) -> (L<W>, [L<W>; 2]) {
    let zero = L::splat(0.0);
    let f0 = -z[0] * z[2];
    let f1 = z[0] * z[1];
    let o0 = ((zero + (-a) * z[0]) + a * z[1]) + zero * z[2];
    let o1 = ((f0 + b * z[0]) + L::splat(-1.0) * z[1]) + zero * z[2];
    let o2 = ((f1 + zero * z[0]) + zero * z[1]) + (-c) * z[2];
    (o0, [o1, o2])
}

impl<const W: usize> LanePlant<W, 2> for LorenzLanes<W> {
    /// `(sin 2t', t'/6)` of φ with t' = k t (zeros without uncertainty).
    type Tt = (L<W>, L<W>);
    #[inline(always)]
    fn time_terms(&self, t: f64) -> (L<W>, L<W>) {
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
                (lane_sin(L::splat(2.0) * tt, self.poly), tt / L::splat(6.0))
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
    fn nominal_drift(&self, _tt: &Self::Tt, z1: L<W>, z2: &[L<W>; 2]) -> (L<W>, [L<W>; 2]) {
        let [a, b, c] = self.nom.map(L::splat);
        lorenz_drift(a, b, c, [z1, z2[0], z2[1]])
    }
    #[inline(always)]
    fn truth_drift(
        &self,
        _tt: &Self::Tt,
        z1: L<W>,
        z2: &[L<W>; 2],
        nominal: (L<W>, [L<W>; 2]),
    ) -> (L<W>, [L<W>; 2]) {
        if self.same_model {
            nominal
        } else {
            lorenz_drift(self.tru[0], self.tru[1], self.tru[2], [z1, z2[0], z2[1]])
        }
    }
    #[inline(always)]
    fn disturbance(
        &self,
        tt: &Self::Tt,
        z1: L<W>,
        z2: &[L<W>; 2],
        u: &[L<W>; 2],
        ns: L<W>,
    ) -> [L<W>; 2] {
        let zero = L::splat(0.0);
        let Some((p, scale, g)) = &self.unc else {
            return [zero; 2];
        };
        // surface_norm_pow(s, p)
        let k = if *p == 0.0 {
            L::splat(1.0)
        } else {
            let v = if *p == 0.5 {
                ns.sqrt()
            } else if *p == 1.0 {
                ns
            } else {
                ns.map(|r| r.powf(*p))
            };
            ns.eq(zero).select(zero, v)
        };
        // phi(t', z) with t' = k t
        let (s2t, t6) = *tt;
        let (x1, x2, x3) = (z1, z2[0], z2[1]);
        let half = L::splat(0.5) * x1 * x1;
        let phi0 = half + s2t * x1 + L::splat(0.2) * x2 + x3 + t6 + s2t * s2t;
        let phi1 = half + L::splat(0.3) * lane_cos(x1, self.poly) + L::splat(0.5) * x2 * x3;
        let sk = *scale * k;
        [
            sk * phi0 + g[0][0] * u[0] + g[0][1] * u[1],
            sk * phi1 + g[1][0] * u[0] + g[1][1] * u[1],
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
fn lane_sin<const W: usize>(x: L<W>, poly: bool) -> L<W> {
    if poly {
        x.sin_poly()
    } else {
        x.map(f64::sin)
    }
}

/// Per-lane `cos` by libm or, with `poly`, by the vectorised polynomial.
#[inline(always)]
fn lane_cos<const W: usize>(x: L<W>, poly: bool) -> L<W> {
    if poly {
        x.cos_poly()
    } else {
        x.map(f64::cos)
    }
}

/// `RegularFormModel::drift` for the Duffing A* and f = −z1³ + l cos(ω t) (`lcos` = l cos ωt).
#[inline(always)]
fn duffing_drift<const W: usize>(
    c1: L<W>,
    c2: L<W>,
    lcos: L<W>,
    z1: L<W>,
    z2: L<W>,
) -> (L<W>, [L<W>; 1]) {
    let zero = L::splat(0.0);
    let f = -(z1 * z1 * z1) + lcos;
    let o0 = (zero + zero * z1) + L::splat(1.0) * z2;
    let o1 = (f + (-c1) * z1) + (-c2) * z2;
    (o0, [o1])
}

impl<const W: usize> LanePlant<W, 1> for DuffingLanes<W> {
    /// `(l cos ωt` of the nominal model, `cos ωt` of the truth plant, `cos(ν k t)` of d).
    type Tt = (L<W>, L<W>, L<W>);
    #[inline(always)]
    fn time_terms(&self, t: f64) -> Self::Tt {
        let zero = L::splat(0.0);
        let [_, _, l, om] = self.nom;
        let lcos = L::splat(l * (om * t).cos());
        let tcos = if self.same_model {
            zero
        } else if self.omega_uniform {
            L::splat((self.tru[3].0[0] * t).cos())
        } else {
            lane_cos(self.tru[3] * L::splat(t), self.poly)
        };
        let dcos = match &self.unc {
            None => zero,
            Some((_, nu, ..)) => match self.ts {
                TimeScale::Uniform(k) => L::splat((nu * (k * t)).cos()),
                TimeScale::PerLane(k) => lane_cos(L::splat(*nu) * (k * L::splat(t)), self.poly),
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
    fn nominal_drift(&self, tt: &Self::Tt, z1: L<W>, z2: &[L<W>; 1]) -> (L<W>, [L<W>; 1]) {
        let [c1, c2, _, _] = self.nom;
        duffing_drift(L::splat(c1), L::splat(c2), tt.0, z1, z2[0])
    }
    #[inline(always)]
    fn truth_drift(
        &self,
        tt: &Self::Tt,
        z1: L<W>,
        z2: &[L<W>; 1],
        nominal: (L<W>, [L<W>; 1]),
    ) -> (L<W>, [L<W>; 1]) {
        if self.same_model {
            return nominal;
        }
        let [c1, c2, l, _] = self.tru;
        duffing_drift(c1, c2, l * tt.1, z1, z2[0])
    }
    #[inline(always)]
    fn disturbance(
        &self,
        tt: &Self::Tt,
        z1: L<W>,
        z2: &[L<W>; 1],
        u: &[L<W>; 1],
        _ns: L<W>,
    ) -> [L<W>; 1] {
        let Some((amp, _, ks, kp, g)) = &self.unc else {
            return [L::splat(0.0)];
        };
        let cos = tt.2;
        [*amp * cos + *ks * lane_sin(z1, self.poly) + *kp * z1 * z2[0] + *g * u[0]]
    }
}
