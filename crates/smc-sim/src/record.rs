//! The trajectory on the output grid.

use smc_core::StateLabel;

use crate::sliding::SlidingEvent;

/// The trajectory sampled on the output grid: times, plant state z (n), input u (m), sliding
/// variable s (m) and controller memory w (q), stored row by row (one row per grid point) in
/// flat buffers preallocated for the whole grid, so recording never allocates during a run.
///
/// What a row holds: in continuous mode, u and s are the controller evaluated at the recorded
/// `(t, z, w)`; in sampled-data mode they are the values *held* at that time (at a sample
/// instant: the values just computed there), and w is the memory as of the last sample instant.
#[derive(Clone, Debug, PartialEq)]
pub struct Record {
    n: usize,
    m: usize,
    q: usize,
    labels: Vec<StateLabel>,
    t: Vec<f64>,
    z: Vec<f64>,
    u: Vec<f64>,
    s: Vec<f64>,
    w: Vec<f64>,
    /// Events of an event-located run ([`crate::Simulation::run_filippov`]); `None` for the
    /// other runs, which locate no events.
    events: Option<Vec<SlidingEvent>>,
}

/// One row of a [`Record`] (also what an observer receives).
#[derive(Clone, Copy, Debug)]
pub struct Sample<'a> {
    /// Index of the grid point.
    pub index: usize,
    /// Time.
    pub t: f64,
    /// Plant state.
    pub z: &'a [f64],
    /// Control input.
    pub u: &'a [f64],
    /// Sliding variable.
    pub s: &'a [f64],
    /// Controller memory.
    pub w: &'a [f64],
}

impl Record {
    /// An empty record with room for `points` rows of dimensions n, m, q; `labels` names the
    /// memory components (length q).
    pub fn with_capacity(
        points: usize,
        n: usize,
        m: usize,
        q: usize,
        labels: Vec<StateLabel>,
    ) -> Self {
        Self {
            n,
            m,
            q,
            labels,
            t: Vec::with_capacity(points),
            z: Vec::with_capacity(points * n),
            u: Vec::with_capacity(points * m),
            s: Vec::with_capacity(points * m),
            w: Vec::with_capacity(points * q),
            events: None,
        }
    }

    /// [`Record::with_capacity`], but an allocation the machine cannot provide (or whose size
    /// overflows) is an error instead of an abort; returns the number of bytes asked for.
    pub fn try_with_capacity(
        points: usize,
        n: usize,
        m: usize,
        q: usize,
        labels: Vec<StateLabel>,
    ) -> Result<Self, u128> {
        let bytes = points as u128 * (1 + n + 2 * m + q) as u128 * 8;
        let mut r = Self::with_capacity(0, n, m, q, labels);
        let ok = (|| {
            r.t.try_reserve_exact(points).ok()?;
            r.z.try_reserve_exact(points.checked_mul(n)?).ok()?;
            r.u.try_reserve_exact(points.checked_mul(m)?).ok()?;
            r.s.try_reserve_exact(points.checked_mul(m)?).ok()?;
            r.w.try_reserve_exact(points.checked_mul(q)?).ok()
        })();
        match ok {
            Some(()) => Ok(r),
            None => Err(bytes),
        }
    }

    /// Appends a row (no allocation while within the capacity given at construction).
    /// Slices must have lengths n, m, m, q.
    pub fn push(&mut self, t: f64, z: &[f64], u: &[f64], s: &[f64], w: &[f64]) {
        debug_assert_eq!(z.len(), self.n);
        debug_assert_eq!(u.len(), self.m);
        debug_assert_eq!(s.len(), self.m);
        debug_assert_eq!(w.len(), self.q);
        self.t.push(t);
        self.z.extend_from_slice(z);
        self.u.extend_from_slice(u);
        self.s.extend_from_slice(s);
        self.w.extend_from_slice(w);
    }

    /// Starts the event list (empty): done by [`crate::Simulation::run_filippov`], whose record
    /// then lists every located event ([`Record::events`]) even when there is none.
    pub fn track_events(&mut self) {
        if self.events.is_none() {
            self.events = Some(Vec::new());
        }
    }

    /// Appends an event (starting the list if needed). Events are pushed in time order.
    pub fn push_event(&mut self, event: SlidingEvent) {
        self.events.get_or_insert_with(Vec::new).push(event);
    }

    /// The located events (crossings of s = 0, entering and leaving the sliding motion), in
    /// time order; `None` for a run that does not locate events.
    pub fn events(&self) -> Option<&[SlidingEvent]> {
        self.events.as_deref()
    }

    /// Number of rows.
    pub fn len(&self) -> usize {
        self.t.len()
    }
    /// `true` when no row was recorded.
    pub fn is_empty(&self) -> bool {
        self.t.is_empty()
    }
    /// Rows the record can hold without reallocating.
    pub fn capacity(&self) -> usize {
        self.t.capacity()
    }
    /// n.
    pub fn state_dim(&self) -> usize {
        self.n
    }
    /// m.
    pub fn input_dim(&self) -> usize {
        self.m
    }
    /// q.
    pub fn memory_dim(&self) -> usize {
        self.q
    }
    /// All recorded times.
    pub fn times(&self) -> &[f64] {
        &self.t
    }
    /// Time of row k.
    pub fn t(&self, k: usize) -> f64 {
        self.t[k]
    }
    /// z of row k.
    pub fn z(&self, k: usize) -> &[f64] {
        &self.z[k * self.n..(k + 1) * self.n]
    }
    /// u of row k.
    pub fn u(&self, k: usize) -> &[f64] {
        &self.u[k * self.m..(k + 1) * self.m]
    }
    /// s of row k.
    pub fn s(&self, k: usize) -> &[f64] {
        &self.s[k * self.m..(k + 1) * self.m]
    }
    /// w of row k.
    pub fn w(&self, k: usize) -> &[f64] {
        &self.w[k * self.q..(k + 1) * self.q]
    }
    /// Row k as a [`Sample`].
    pub fn sample(&self, k: usize) -> Sample<'_> {
        Sample {
            index: k,
            t: self.t[k],
            z: self.z(k),
            u: self.u(k),
            s: self.s(k),
            w: self.w(k),
        }
    }
    /// The last row, if any.
    pub fn last(&self) -> Option<Sample<'_>> {
        self.len().checked_sub(1).map(|k| self.sample(k))
    }
    /// Labels of the memory components.
    pub fn memory_labels(&self) -> &[StateLabel] {
        &self.labels
    }
    /// Index of the memory component labelled `name` (scalar label, or the first of a vector).
    pub fn memory_index(&self, name: &str) -> Option<usize> {
        self.labels.iter().position(|l| l.name == name)
    }
    /// Printable name of memory component i (`"sigma1"`, `"kappa_hat"`).
    pub fn memory_name(&self, i: usize) -> String {
        let l = self.labels[i];
        match l.index {
            Some(k) => format!("{}{k}", l.name),
            None => l.name.to_string(),
        }
    }
    /// Component i of z over all rows.
    pub fn z_component(&self, i: usize) -> impl Iterator<Item = f64> + '_ {
        self.z.iter().skip(i).step_by(self.n).copied()
    }
    /// Component i of u over all rows (empty when m = 0, as the buffer is empty).
    pub fn u_component(&self, i: usize) -> impl Iterator<Item = f64> + '_ {
        self.u.iter().skip(i).step_by(self.m.max(1)).copied()
    }
    /// Component i of w over all rows.
    pub fn w_component(&self, i: usize) -> impl Iterator<Item = f64> + '_ {
        self.w.iter().skip(i).step_by(self.q.max(1)).copied()
    }
}
