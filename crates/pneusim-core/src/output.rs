//! The output grid t_k = k·Δ (MODEL.md §8) and the pieces of dense output that fill it.

use pneusim_ode::DenseStep;

use crate::model::{Layout, State};

/// The output instants t_k = k·Δ for k = `next` … `last` not yet sampled.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct OutputGrid {
    /// Spacing Δ \[s\].
    pub interval: f64,
    /// Index of the next instant to sample.
    pub next: usize,
    /// Index of the last instant.
    pub last: usize,
}

impl OutputGrid {
    /// A grid with no instants.
    pub const NONE: OutputGrid = OutputGrid { interval: 1.0, next: 1, last: 0 };

    /// The grid k·Δ, k = 0 … round(duration/Δ) (MODEL.md §8).
    pub fn new(duration: f64, interval: f64) -> OutputGrid {
        OutputGrid { interval, next: 0, last: (duration / interval).round() as usize }
    }

    /// The time of instant `k`.
    #[inline]
    pub fn time(&self, k: usize) -> f64 {
        (k as i64) as f64 * self.interval
    }

    /// The times of the first `n` instants, [`OutputGrid::time`] of 0 … n − 1.
    pub fn times(&self, n: usize) -> Vec<f64> {
        let Ok(n) = i32::try_from(n) else {
            return (0..n).map(|k| self.time(k)).collect();
        };
        // The same numbers as `time`, from a conversion that vectorises (i32 → f64).
        #[cfg(target_arch = "x86_64")]
        if std::arch::is_x86_feature_detected!("avx2") {
            // SAFETY: the processor supports AVX2, checked just above.
            return unsafe { times_avx2(n, self.interval) };
        }
        times_lanes(n, self.interval)
    }

    /// The time of the last instant, round(duration/Δ)·Δ.
    pub fn end(&self) -> f64 {
        self.time(self.last)
    }

    /// Marks the unsampled instants up to and including `t1` as sampled and returns them.
    #[inline]
    pub fn take_until(&mut self, t1: f64) -> std::ops::Range<usize> {
        let start = self.next;
        // The first instant after t1: floor(t1/Δ) + 1, corrected for rounding of k·Δ.
        let mut end = ((t1 / self.interval).floor() as usize).saturating_add(1).min(self.last + 1).max(start);
        // The rounding of t1/Δ and of k·Δ puts that at most one instant off. One test each way
        // before a loop: a bare loop is compiled to a vectorised search that scans dozens of
        // instants (and converts each to f64) on every step to move by one at most.
        if end > start && self.time(end - 1) > t1 {
            end -= 1;
            while end > start && self.time(end - 1) > t1 {
                end -= 1;
            }
        } else if end <= self.last && self.time(end) <= t1 {
            end += 1;
            while end <= self.last && self.time(end) <= t1 {
                end += 1;
            }
        }
        self.next = end;
        start..end
    }
}

/// A run of output instants t_k = k·Δ, k ∈ `instants`, inside one solver step, with that
/// step's dense output (the `n` states of its [`Layout`]).
#[derive(Debug, Clone)]
pub struct Segment {
    /// Indices k of the instants.
    pub instants: std::ops::Range<usize>,
    /// Δ \[s\].
    pub interval: f64,
    /// At a stop: the position x it pins (v is then 0).
    pub pinned: Option<f64>,
    /// The stroke L: position samples are held within [0, L] ([`Segment::append_to`]).
    pub stroke: f64,
    /// Number of states.
    n: usize,
    /// What the states are.
    layout: Layout,
    t_prev: f64,
    h: f64,
    y0: [f64; Layout::MAX_LEN],
    y1: [f64; Layout::MAX_LEN],
    q1: [f64; Layout::MAX_LEN],
    q2: [f64; Layout::MAX_LEN],
    q3: [f64; Layout::MAX_LEN],
}

impl Segment {
    /// The segment of `instants` on the interpolant `dense` of one step of a piston with
    /// stroke `stroke`.
    pub fn new<const N: usize>(
        instants: std::ops::Range<usize>,
        interval: f64,
        dense: &DenseStep<N>,
        pinned: Option<f64>,
        layout: Layout,
        stroke: f64,
    ) -> Segment {
        let pad = |a: &[f64; N]| std::array::from_fn(|i| if i < N { a[i] } else { 0.0 });
        Segment {
            instants,
            interval,
            pinned,
            stroke,
            n: N,
            layout,
            t_prev: dense.t_prev,
            h: dense.h,
            y0: pad(&dense.y_prev),
            y1: pad(&dense.y),
            q1: pad(&dense.q1),
            q2: pad(&dense.q2),
            q3: pad(&dense.q3),
        }
    }

    /// Number of states it carries.
    pub fn len(&self) -> usize {
        self.n
    }

    /// Never empty.
    pub fn is_empty(&self) -> bool {
        false
    }

    /// θ_j = (t_{k0+j} − t_prev)/h = a + j·b of the segment's instants on its step: (a, b) =
    /// ((k0·Δ − t_prev)/h, Δ/h), and (0, 0) on an empty step.
    #[inline]
    fn theta_line(&self) -> (f64, f64) {
        if self.h > 0.0 {
            ((self.instants.start as f64 * self.interval - self.t_prev) / self.h, self.interval / self.h)
        } else {
            (0.0, 0.0)
        }
    }

    /// Component `i` of the interpolant at the segment's instants as a polynomial in their
    /// index j = k − k0, lowest power first ([`shifted`] onto the θ line (a, b) =
    /// [`Segment::theta_line`]): the quartic in θ
    ///
    /// ```text
    /// (1−θ)y0 + θ[y1 + (1−θ)(q1 + θq2 + θ²q3)] = y0 + θ(y1 − y0 + q1) + θ²(q2 − q1) + θ³(q3 − q2) − θ⁴q3,
    /// ```
    ///
    /// a cubic where q3 = 0 (RODAS4), with a 0 for its fifth coefficient.
    #[inline]
    fn in_index(&self, i: usize, (a, b): (f64, f64)) -> [f64; 5] {
        let (y0, y1, q1, q2, q3) = (self.y0[i], self.y1[i], self.q1[i], self.q2[i], self.q3[i]);
        if q3 == 0.0 {
            let [d0, d1, d2, d3] = shifted_cubic([y0, y1 - y0 + q1, q2 - q1, -q2], a, b);
            [d0, d1, d2, d3, 0.0]
        } else {
            shifted([y0, y1 - y0 + q1, q2 - q1, q3 - q2, -q3], a, b)
        }
    }

    /// [`Segment::in_index`] of x, v, p1 and p2 at once, one state per lane of AVX2 registers
    /// (the polynomials' coefficient k of the four states in the k-th register): the same
    /// operations in the same order (no fused multiply-add), so the same numbers. Also
    /// whether all four are cubics (q3 = 0, the last coefficient 0).
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    fn mechanics_in_index_avx2(&self, (a, b): (f64, f64)) -> ([std::arch::x86_64::__m256d; 5], bool) {
        use std::arch::x86_64::{
            _CMP_EQ_OQ, _mm256_add_pd, _mm256_blendv_pd, _mm256_cmp_pd, _mm256_loadu_pd, _mm256_movemask_pd,
            _mm256_mul_pd, _mm256_set1_pd, _mm256_setzero_pd, _mm256_sub_pd, _mm256_xor_pd,
        };
        const { assert!(Layout::MAX_LEN >= 4) };
        // SAFETY: each array holds at least four values (checked above); unaligned loads.
        let load = |v: &[f64; Layout::MAX_LEN]| unsafe { _mm256_loadu_pd(v.as_ptr()) };
        let (y0, y1, q1, q2, q3) =
            (load(&self.y0), load(&self.y1), load(&self.q1), load(&self.q2), load(&self.q3));
        let (add, sub, mul) = (_mm256_add_pd, _mm256_sub_pd, _mm256_mul_pd);
        let zero = _mm256_setzero_pd();
        // −v as a sign flip, as the scalar negation (0 − v would turn −0 into +0).
        let neg = |v| _mm256_xor_pd(v, _mm256_set1_pd(-0.0));
        let (va, vb) = (_mm256_set1_pd(a), _mm256_set1_pd(b));
        let c1 = add(sub(y1, y0), q1);
        let c2 = sub(q2, q1);
        // The cubic where q3 = 0: shifted_cubic of [y0, c1, c2, −q2].
        let c3 = neg(q2);
        let b2 = mul(vb, vb);
        let a3c3 = mul(mul(_mm256_set1_pd(3.0), va), c3);
        let cubic = [
            add(y0, mul(va, add(c1, mul(va, add(c2, mul(va, c3)))))),
            mul(vb, add(c1, mul(va, add(mul(_mm256_set1_pd(2.0), c2), a3c3)))),
            mul(b2, add(c2, a3c3)),
            mul(mul(b2, vb), c3),
            zero,
        ];
        // The quartic elsewhere: shifted of [y0, c1, c2, q3 − q2, −q3].
        let mut e = [y0, c1, c2, sub(q3, q2), neg(q3)];
        for i in 0..4 {
            for k in (i..4).rev() {
                e[k] = add(e[k], mul(va, e[k + 1]));
            }
        }
        let mut power = _mm256_set1_pd(1.0);
        for ek in &mut e {
            *ek = mul(*ek, power);
            power = mul(power, vb);
        }
        let is_cubic = _mm256_cmp_pd::<_CMP_EQ_OQ>(q3, zero);
        let d = std::array::from_fn(|k| _mm256_blendv_pd(e[k], cubic[k], is_cubic));
        (d, _mm256_movemask_pd(is_cubic) == 0b1111)
    }

    /// The state at instant k; `temperature` fills T1, T2 when the segment has none. The same
    /// numbers as [`Segment::append_to`] appends where the processor has fused multiply-add
    /// (Horner's rule fused), else equal to rounding.
    pub fn state(&self, k: usize, temperature: f64) -> State {
        let (line, j) = (self.theta_line(), k as f64 - self.instants.start as f64);
        let y: Vec<f64> = (0..self.n)
            .map(|i| {
                let d = self.in_index(i, line);
                d[..4].iter().rev().fold(d[4], |p, &dk| j.mul_add(p, dk))
            })
            .collect();
        let mut s = self.layout.read(&y, temperature);
        s.x = s.x.clamp(0.0, self.stroke);
        if let Some(x) = self.pinned {
            (s.x, s.v) = (x, 0.0);
        }
        s
    }

    /// The states at the two ends of the segment's step (x, v pinned at a stop), in the order
    /// of its layout (the first [`Segment::len`] entries).
    pub fn ends(&self) -> [[f64; Layout::MAX_LEN]; 2] {
        let mut ends = [self.y0, self.y1];
        if let Some(x) = self.pinned {
            for end in &mut ends {
                (end[0], end[1]) = (x, 0.0);
            }
        }
        ends
    }

    /// Appends the states at the segment's instants to `columns` (one per state, each
    /// holding exactly the instants before this segment), one state component at a time so
    /// that each loop is a plain polynomial evaluation.
    ///
    /// Position samples are held within the stroke [0, L]. A free piston leaves a stop with
    /// v = 0 and reaches one at an impact located in time to within 1e-12 s, and the
    /// interpolant of the step next to such an end can stray past the stop by its own error
    /// (up to a few 1e-11 m measured at the default tolerances): a position the model does
    /// not have. The bounds are applied in the kernel that evaluates the interpolant, so that
    /// every user of a segment (a run, the stepping API) reads the same positions; a pass
    /// over the x column at the end of a run did this before.
    pub fn append_to(&self, columns: &mut [Vec<f64>]) {
        self.append_with_force(columns, None);
    }

    /// [`Segment::append_to`]; with `force` = (its column, (A1, A2)), also the cylinder force
    /// F_c = p1·A1 − p2·A2 of the pressure samples ([`crate::model::cylinder_force`], the same
    /// numbers), in the same pass as p1 and p2, while they are in registers. (A pass over the
    /// two pressure columns at the end of a run read them back from memory: 160 kB for fig8;
    /// the run took 1.5–5 % longer, paired timings.)
    pub fn append_with_force(&self, columns: &mut [Vec<f64>], force: Option<(&mut Vec<f64>, (f64, f64))>) {
        let (n, line) = (self.instants.len(), self.theta_line());
        let paired = force.is_some() && self.n >= 4;
        #[cfg(target_arch = "x86_64")]
        let force = match force {
            Some((force, areas))
                if paired
                    && std::arch::is_x86_feature_detected!("avx2")
                    && std::arch::is_x86_feature_detected!("fma") =>
            {
                // x, v, p1, p2 and the force in one pass (x and v constant at a stop); further
                // states one at a time.
                let (head, tail) = columns.split_at_mut(4);
                let [x, v, p1, p2] = head else { unreachable!("paired: at least four states") };
                let columns = [x, v, p1, p2, force];
                // SAFETY: the processor supports AVX2 and FMA, checked just above.
                unsafe {
                    let (d, cubics) = self.mechanics_in_index_avx2(line);
                    let position = (self.stroke, self.pinned);
                    match (cubics, areas.0 == areas.1) {
                        (true, true) => append_mechanics_avx2::<4, true>(columns, n, d, position, areas),
                        (true, false) => append_mechanics_avx2::<4, false>(columns, n, d, position, areas),
                        (false, true) => append_mechanics_avx2::<5, true>(columns, n, d, position, areas),
                        (false, false) => append_mechanics_avx2::<5, false>(columns, n, d, position, areas),
                    }
                }
                for (i, column) in tail.iter_mut().enumerate().take(self.n - 4) {
                    append_polynomial(column, n, self.in_index(i + 4, line), None);
                }
                return;
            }
            force => force,
        };
        for (i, column) in columns.iter_mut().enumerate().take(self.n) {
            debug_assert_eq!(column.len(), self.instants.start);
            match (i, self.pinned) {
                (0, Some(x)) => append_constant(column, n, x),
                (1, Some(_)) => append_constant(column, n, 0.0),
                (2 | 3, _) if paired => {}
                _ => {
                    let d = self.in_index(i, line);
                    let bounds = (i == 0).then_some((0.0, self.stroke));
                    if d[4] == 0.0 {
                        append_polynomial(column, n, [d[0], d[1], d[2], d[3]], bounds);
                    } else {
                        append_polynomial(column, n, d, bounds);
                    }
                }
            }
        }
        if let Some((force, areas)) = force.filter(|_| paired) {
            let (d1, d2) = (self.in_index(2, line), self.in_index(3, line));
            let (head, tail) = columns.split_at_mut(3);
            let columns = [&mut head[2], &mut tail[0], force];
            if d1[4] == 0.0 && d2[4] == 0.0 {
                let cubic = |d: [f64; 5]| [d[0], d[1], d[2], d[3]];
                append_pressures(columns, n, [cubic(d1), cubic(d2)], areas);
            } else {
                append_pressures(columns, n, [d1, d2], areas);
            }
        }
    }
}

/// Appends p1 and p2 (polynomials `d` in the index, as [`append_polynomial`]) and the
/// cylinder force of each pair of samples to `columns` = [p1, p2, force].
#[inline]
fn append_pressures<const D: usize>(
    columns: [&mut Vec<f64>; 3],
    n: usize,
    d: [[f64; D]; 2],
    areas: (f64, f64),
) {
    let [p1, p2, force] = columns;
    append_polynomial(p1, n, d[0], None);
    append_polynomial(p2, n, d[1], None);
    let start = force.len();
    let (a1, a2) = areas;
    force.extend(
        p1[start..].iter().zip(&p2[start..]).map(|(&p1, &p2)| crate::model::cylinder_force(p1, p2, a1, a2)),
    );
}

/// The polynomials `d` of x, v, p1 and p2 (as [`append_polynomial_avx2`]) appended to
/// `columns` = [x, v, p1, p2, force] in one pass, and the cylinder force of each pair of
/// pressure samples as [`crate::model::cylinder_force`] rounds it (`EQUAL_AREAS`: A1 = A2):
/// the same numbers as those functions, with one loop over the instants instead of one per
/// column. `(stroke, pinned)`: x is held within [0, stroke]; at a stop, x is the pinned
/// position and v is 0.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
fn append_mechanics_avx2<const D: usize, const EQUAL_AREAS: bool>(
    columns: [&mut Vec<f64>; 5],
    n: usize,
    d: [std::arch::x86_64::__m256d; 5],
    (stroke, pinned): (f64, Option<f64>),
    (a1, a2): (f64, f64),
) {
    use std::arch::x86_64::{
        _mm256_add_pd, _mm256_max_pd, _mm256_min_pd, _mm256_permute4x64_pd, _mm256_set_pd, _mm256_set1_pd,
        _mm256_setzero_pd, _mm256_storeu_pd,
    };
    let groups = n.div_ceil(GROUP);
    let len = columns[0].len();
    let [cx, cv, c1, c2, cf] = columns;
    for c in [&mut *cx, &mut *cv, &mut *c1, &mut *c2, &mut *cf] {
        debug_assert_eq!(c.len(), len);
        c.reserve(GROUP * groups);
    }
    // Each state's coefficients in every lane: lane i of each register of `d`.
    let (ex, ev, e1, e2): ([_; D], [_; D], [_; D], [_; D]) = (
        std::array::from_fn(|k| _mm256_permute4x64_pd::<0b00_00_00_00>(d[k])),
        std::array::from_fn(|k| _mm256_permute4x64_pd::<0b01_01_01_01>(d[k])),
        std::array::from_fn(|k| _mm256_permute4x64_pd::<0b10_10_10_10>(d[k])),
        std::array::from_fn(|k| _mm256_permute4x64_pd::<0b11_11_11_11>(d[k])),
    );
    let (lo, hi) = (_mm256_setzero_pd(), _mm256_set1_pd(stroke));
    let held = pinned.map(|x| (_mm256_set1_pd(x), _mm256_setzero_pd()));
    let (va1, va2) = (_mm256_set1_pd(a1), _mm256_set1_pd(a2));
    let step = _mm256_set1_pd(GROUP as f64);
    let mut j = _mm256_set_pd(3.0, 2.0, 1.0, 0.0);
    // SAFETY: `reserve` made room for GROUP·groups values after the first `len` of each
    // column; exactly those are written, and only the first n become part of the columns.
    unsafe {
        let out = [&mut *cx, &mut *cv, &mut *c1, &mut *c2, &mut *cf].map(|c| c.as_mut_ptr().add(len));
        for g in 0..groups {
            let (x, v) = match held {
                Some(held) => held,
                None => (_mm256_min_pd(_mm256_max_pd(horner_lanes(&ex, j), lo), hi), horner_lanes(&ev, j)),
            };
            let (p1, p2) = (horner_lanes(&e1, j), horner_lanes(&e2, j));
            let f = force_lanes(p1, p2, (va1, va2), EQUAL_AREAS);
            for (o, value) in out.iter().zip([x, v, p1, p2, f]) {
                _mm256_storeu_pd(o.add(GROUP * g), value);
            }
            j = _mm256_add_pd(j, step);
        }
        for c in [cx, cv, c1, c2, cf] {
            c.set_len(len + n);
        }
    }
}

/// Appends `n` copies of `value` to `column` (x and v of a piston held at a stop): a plain
/// fill of the spare capacity, which compiles to wide stores (`Vec::resize` writes one value
/// at a time).
#[inline]
fn append_constant(column: &mut Vec<f64>, n: usize, value: f64) {
    column.reserve(n);
    let len = column.len();
    for slot in &mut column.spare_capacity_mut()[..n] {
        slot.write(value);
    }
    // SAFETY: the n values after the first `len` were written just above.
    unsafe { column.set_len(len + n) };
}

/// [`shifted`] for a cubic, written out: p(a), p'(a)·b, p''(a)/2·b², p'''(a)/6·b³, whose chains
/// of dependent operations are half as long as those of the synthetic division (this runs for
/// every state of every step).
#[inline]
fn shifted_cubic([c0, c1, c2, c3]: [f64; 4], a: f64, b: f64) -> [f64; 4] {
    let b2 = b * b;
    [
        c0 + a * (c1 + a * (c2 + a * c3)),
        b * (c1 + a * (2.0 * c2 + 3.0 * a * c3)),
        b2 * (c2 + 3.0 * a * c3),
        b2 * b * c3,
    ]
}

/// The coefficients of p(a + b·j) in powers of j, for p with coefficients `c` (lowest power
/// first): a Taylor shift by a (repeated synthetic division, Horner's), then the powers of b.
/// With a, b·j in [0, 1], as on a step's instants, every term stays within the size of the
/// coefficients and the rounding within a few ulps of the largest.
#[inline]
fn shifted<const D: usize>(c: [f64; D], a: f64, b: f64) -> [f64; D] {
    let mut e = c;
    for i in 0..D.saturating_sub(1) {
        for k in (i..D - 1).rev() {
            e[k] += a * e[k + 1];
        }
    }
    let mut power = 1.0;
    for ek in &mut e {
        *ek *= power;
        power *= b;
    }
    e
}

/// k·Δ for k = 0 … n − 1 (one multiplication each: the same numbers in every lane width).
#[inline(always)]
fn times_lanes(n: i32, interval: f64) -> Vec<f64> {
    (0..n).map(|k| f64::from(k) * interval).collect()
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
fn times_avx2(n: i32, interval: f64) -> Vec<f64> {
    times_lanes(n, interval)
}

/// Appends d0 + j·(d1 + j·(d2 + …)) (coefficients `d`, lowest power first; Horner's rule) for
/// j = 0 … n − 1 to `column`: a step's dense output at its output instants
/// ([`Segment::append_to`]), a cubic in j for RODAS4 (three multiply-adds per value), a
/// quartic for Rodas5P; with `bounds` = (lo, hi) each value is held within [lo, hi].
///
/// This fills most of a run's output and is written so that it vectorises. On x86-64
/// processors with AVX2 and fused multiply-add it runs as [`append_polynomial_avx2`], four
/// lanes with each `x·y + z` fused (one rounding instead of two; eight AVX-512 lanes measured
/// slower, and the compiled generic kernel's scalar remainder cost about as much as its vector
/// loop on a step's few dozen instants); elsewhere each is a multiply then an add.
#[inline]
fn append_polynomial<const D: usize>(
    column: &mut Vec<f64>,
    n: usize,
    d: [f64; D],
    bounds: Option<(f64, f64)>,
) {
    #[cfg(target_arch = "x86_64")]
    if std::arch::is_x86_feature_detected!("avx2") && std::arch::is_x86_feature_detected!("fma") {
        // SAFETY: the processor supports AVX2 and FMA, checked just above.
        unsafe {
            match bounds {
                None => append_polynomial_avx2::<D, false>(column, n, d, (0.0, 0.0)),
                Some(bounds) => append_polynomial_avx2::<D, true>(column, n, d, bounds),
            }
        }
        return;
    }
    append_polynomial_lanes(column, n, d, |x, y, z| x * y + z, bounds);
}

/// Values per group of [`append_polynomial_avx2`], the lanes of one AVX2 register: a column
/// it appends to may receive up to `GROUP − 1` values past its end (in its spare capacity),
/// so a column sized beforehand holds `GROUP − 1` more than its instants.
pub(crate) const GROUP: usize = 4;

/// [`append_polynomial_lanes`] with `f64::mul_add`, written out in AVX2 intrinsics: whole
/// groups of four values, the last group's surplus written past the column's end (into its
/// spare capacity, never made part of it), so that a step's few dozen instants need no scalar
/// remainder loop. j is counted in f64 (exact below 2⁵³): the same numbers as the generic
/// kernel with `f64::mul_add`. With `BOUNDED` each value is held within `(lo, hi)`.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
fn append_polynomial_avx2<const D: usize, const BOUNDED: bool>(
    column: &mut Vec<f64>,
    n: usize,
    d: [f64; D],
    (lo, hi): (f64, f64),
) {
    use std::arch::x86_64::{
        _mm256_add_pd, _mm256_max_pd, _mm256_min_pd, _mm256_set_pd, _mm256_set1_pd, _mm256_storeu_pd,
    };
    let (lo, hi) = (_mm256_set1_pd(lo), _mm256_set1_pd(hi));
    let len = column.len();
    let groups = n.div_ceil(GROUP);
    column.reserve(GROUP * groups);
    let step = _mm256_set1_pd(GROUP as f64);
    let d = d.map(|x| _mm256_set1_pd(x));
    // The indices of the first group, j = 0 … GROUP − 1 (highest lane first).
    let mut j = _mm256_set_pd(3.0, 2.0, 1.0, 0.0);
    // SAFETY: `reserve` made room for GROUP·groups values after the first `len`; exactly
    // those are written, and only the first n ≤ GROUP·groups become part of the column.
    unsafe {
        let end = column.as_mut_ptr().add(len);
        for g in 0..groups {
            let mut p = horner_lanes(&d, j);
            if BOUNDED {
                p = _mm256_min_pd(_mm256_max_pd(p, lo), hi);
            }
            _mm256_storeu_pd(end.add(GROUP * g), p);
            j = _mm256_add_pd(j, step);
        }
        column.set_len(len + n);
    }
}

/// The cylinder force p1·A1 − p2·A2 in each lane, rounded as [`crate::model::cylinder_force`]
/// rounds it: (p1 − p2)·A1 where `equal` (A1 = A2).
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
#[inline]
fn force_lanes(
    p1: std::arch::x86_64::__m256d,
    p2: std::arch::x86_64::__m256d,
    (a1, a2): (std::arch::x86_64::__m256d, std::arch::x86_64::__m256d),
    equal: bool,
) -> std::arch::x86_64::__m256d {
    use std::arch::x86_64::{_mm256_mul_pd, _mm256_sub_pd};
    if equal {
        _mm256_mul_pd(_mm256_sub_pd(p1, p2), a1)
    } else {
        _mm256_sub_pd(_mm256_mul_pd(p1, a1), _mm256_mul_pd(p2, a2))
    }
}

/// d0 + j·(d1 + j·(d2 + …)) in each lane of `j` by Horner's rule, every step one fused
/// multiply-add: the polynomial of both AVX2 kernels.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
#[inline]
fn horner_lanes<const D: usize>(
    d: &[std::arch::x86_64::__m256d; D],
    j: std::arch::x86_64::__m256d,
) -> std::arch::x86_64::__m256d {
    let mut p = d[D - 1];
    for k in (0..D - 1).rev() {
        p = std::arch::x86_64::_mm256_fmadd_pd(j, p, d[k]);
    }
    p
}

/// The kernel, with `madd(x, y, z)` = x·y + z fused or not; j counted in f64, as by the AVX2
/// kernel.
#[inline(always)]
fn append_polynomial_lanes<const D: usize>(
    column: &mut Vec<f64>,
    n: usize,
    d: [f64; D],
    madd: impl Fn(f64, f64, f64) -> f64,
    bounds: Option<(f64, f64)>,
) {
    let mut j = 0.0;
    column.extend((0..n).map(|_| {
        let value = d[..D - 1].iter().rev().fold(d[D - 1], |p, &dk| madd(j, p, dk));
        j += 1.0;
        bounds.map_or(value, |(lo, hi)| value.clamp(lo, hi))
    }));
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn times_are_the_instants_bit_for_bit() {
        let grid = OutputGrid::new(0.7, 1e-4);
        let times = grid.times(grid.last + 1);
        assert_eq!(times.len(), 7001);
        for (k, &t) in times.iter().enumerate() {
            assert_eq!(t, grid.time(k), "instant {k}");
        }
    }

    #[test]
    fn take_until_takes_exactly_the_instants_up_to_a_time() {
        // Step ends on instants, one ulp either side of them and in between, for spacings
        // whose multiples round both ways; each call takes the instants k·Δ ≤ t1 not yet taken.
        for interval in [1e-4, 1e-3, 0.1, 1.0 / 3.0, 7.3e-5] {
            let mut grid = OutputGrid::new(2000.0 * interval, interval);
            let mut ends = Vec::new();
            for k in (0..=2003).step_by(7) {
                let t = grid.time(k);
                ends.extend([t.next_down(), t, t.next_up(), t + 0.37 * interval]);
            }
            ends.sort_by(f64::total_cmp);
            let mut next = 0;
            for t1 in ends {
                let taken = grid.take_until(t1);
                let want_end =
                    (0..=grid.last).find(|&k| grid.time(k) > t1).unwrap_or(grid.last + 1).max(next);
                assert_eq!(taken, next..want_end, "Δ = {interval}, t1 = {t1}");
                next = want_end;
            }
            assert_eq!(next, grid.last + 1, "Δ = {interval}: every instant taken");
        }
    }

    #[test]
    fn a_segments_states_are_its_appended_samples() {
        // One step's interpolant of four states with 37 instants in it: q3 ≠ 0 (Rodas5P's),
        // and q3 = 0 (RODAS4's, appended as a cubic).
        for q3 in [[2e-6, -1e-3, 50.0, -20.0], [0.0; 4]] {
            let dense = DenseStep::<4> {
                t_prev: 0.01234,
                h: 3.7e-3,
                y_prev: [0.05, 1.2, 3.1e5, 5.9e5],
                y: [0.0545, 1.25, 3.3e5, 5.7e5],
                q1: [1e-4, -2e-2, 3e3, -1.5e3],
                q2: [-3e-5, 1e-2, -7e2, 4e2],
                q3,
            };
            let layout = Layout { temperatures: false, spool: false, tubes: false, bristle: false };
            let first = (dense.t_prev / 1e-4).ceil() as usize;
            let segment = Segment::new(first..first + 37, 1e-4, &dense, None, layout, f64::INFINITY);
            let mut columns: Vec<Vec<f64>> = (0..4).map(|_| vec![0.0; first]).collect();
            segment.append_to(&mut columns);
            #[cfg(target_arch = "x86_64")]
            let fused =
                std::arch::is_x86_feature_detected!("avx2") && std::arch::is_x86_feature_detected!("fma");
            #[cfg(not(target_arch = "x86_64"))]
            let fused = false;
            for k in segment.instants.clone() {
                let s = segment.state(k, 293.15);
                for (i, value) in [s.x, s.v, s.p1, s.p2].into_iter().enumerate() {
                    let sample = columns[i][k];
                    if fused {
                        assert_eq!(value, sample, "instant {k}, state {i}");
                    } else {
                        assert!((value - sample).abs() <= 1e-15 * sample.abs(), "instant {k}, state {i}");
                    }
                }
            }
        }
    }

    #[test]
    fn position_samples_are_held_within_the_stroke() {
        // An interpolant of x that runs from below 0 to past L = 0.1 over segments of 0 to 9
        // instants (whole groups of lanes and remainders) and of 37, cubic (RODAS4's) and
        // quartic: every position sample, appended or from `state`, is the unbounded
        // interpolant's held within [0, L], the other columns are the unbounded ones.
        let layout = Layout { temperatures: false, spool: false, tubes: false, bristle: false };
        for q3 in [[2e-6, -1e-3, 50.0, -20.0], [0.0; 4]] {
            for len in (0..10usize).chain([37]) {
                let dense = DenseStep::<4> {
                    t_prev: 0.0,
                    // The first instant at the step's start, the last at its end.
                    h: len.saturating_sub(1).max(1) as f64 * 1e-4,
                    y_prev: [-3.8e-11, 1.2, 3.1e5, 5.9e5],
                    y: [0.1 + 5.5e-12, 1.25, 3.3e5, 5.7e5],
                    q1: [-4e-2, -2e-2, 3e3, -1.5e3],
                    q2: [1e-2, 1e-2, -7e2, 4e2],
                    q3,
                };
                let bounded = Segment::new(0..len, 1e-4, &dense, None, layout, 0.1);
                let free = Segment::new(0..len, 1e-4, &dense, None, layout, f64::INFINITY);
                let (mut got, mut want) = (vec![Vec::new(); 4], vec![Vec::new(); 4]);
                bounded.append_to(&mut got);
                free.append_to(&mut want);
                for v in &mut want[0] {
                    *v = v.clamp(0.0, 0.1);
                }
                assert_eq!(got, want, "{len} instants, q3 = {:?}", q3);
                // Both bounds bind: the interpolant starts below 0 and ends past L.
                assert!(len < 2 || (got[0][0] == 0.0 && got[0][len - 1] == 0.1), "{:?}", got[0]);
                for k in 0..len {
                    let s = bounded.state(k, 293.15);
                    assert!((0.0..=0.1).contains(&s.x), "state x = {} at {k}", s.x);
                }
            }
        }
    }

    #[test]
    fn the_force_is_the_cylinder_force_of_the_pressure_samples() {
        // Segments of 0 to 9 and 37 instants (whole groups of lanes and remainders), one
        // after another into the same columns, on RODAS4's cubic (q3 = 0) and a quartic
        // interpolant, with equal and unequal areas: p1 and p2 as `append_to` gives them, and
        // the force of each pair as cylinder_force rounds it. With AVX2 the states and force
        // come from one kernel: quartics, cubics, a mix of both (each state is appended at its
        // own degree without it), a stroke inside the positions' range, and a piston held at
        // a stop (x and v constant).
        let layout = Layout { temperatures: false, spool: false, tubes: false, bristle: false };
        let cases = [[2e-6, -1e-3, 50.0, -20.0], [0.0; 4], [0.0, -1e-3, 0.0, -20.0]];
        let positions = [(f64::INFINITY, None), (0.052, None), (0.3, Some(0.0)), (0.3, Some(0.3))];
        for (q3, (stroke, pinned)) in cases.iter().flat_map(|&q3| positions.map(|p| (q3, p))) {
            for areas in [(4.9e-4, 4.9e-4), (4.9e-4, 4.4e-4)] {
                let (mut with, mut without, mut force) =
                    (vec![Vec::new(); 4], vec![Vec::new(); 4], Vec::new());
                let mut first = 0;
                for len in (0..10).chain([37]) {
                    let dense = DenseStep::<4> {
                        t_prev: first as f64 * 1e-4 - 3e-5,
                        h: (len as f64 + 0.6) * 1e-4,
                        y_prev: [0.05, 1.2, 3.1e5, 5.9e5],
                        y: [0.0545, 1.25, 3.3e5, 5.7e5],
                        q1: [1e-4, -2e-2, 3e3, -1.5e3],
                        q2: [-3e-5, 1e-2, -7e2, 4e2],
                        q3,
                    };
                    let segment = Segment::new(first..first + len, 1e-4, &dense, pinned, layout, stroke);
                    segment.append_with_force(&mut with, Some((&mut force, areas)));
                    segment.append_to(&mut without);
                    first += len;
                }
                assert_eq!(with, without, "the states");
                match pinned {
                    Some(x) => assert!(with[0].iter().all(|&v| v == x) && with[1].iter().all(|&v| v == 0.0)),
                    None if stroke < 1.0 => assert!(with[0].contains(&stroke), "the stroke binds"),
                    None => {}
                }
                assert_eq!(force.len(), first);
                for k in 0..first {
                    let want = crate::model::cylinder_force(with[2][k], with[3][k], areas.0, areas.1);
                    assert_eq!(force[k], want, "sample {k}, areas {areas:?}");
                }
            }
        }
    }

    /// c0 + x·(c1 + x·(c2 + …)), each product and sum rounded on its own.
    fn horner(c: &[f64], x: f64) -> f64 {
        c.iter().rev().fold(0.0, |p, &ck| ck + x * p)
    }

    #[test]
    fn the_polynomial_kernels_evaluate_the_polynomial() {
        // Whichever kernel this processor takes, and both formulas, against Horner's rule: a
        // quartic and a cubic in the index j.
        fn check<const D: usize>(d: [f64; D]) {
            let (mut taken, mut fused, mut plain) = (Vec::new(), Vec::new(), Vec::new());
            append_polynomial(&mut taken, 1001, d, None);
            append_polynomial_lanes(&mut fused, 1001, d, f64::mul_add, None);
            append_polynomial_lanes(&mut plain, 1001, d, |x, y, z| x * y + z, None);
            assert_eq!(taken.len(), 1001);
            for j in 0..1001 {
                let want = horner(&d, j as f64);
                assert_eq!(plain[j], want, "degree {}, j = {j}, multiply then add", D - 1);
                assert!(
                    (fused[j] - want).abs() <= 1e-15 * want.abs(),
                    "j = {j}, fused: {} vs {want}",
                    fused[j]
                );
                assert!(
                    taken[j] == fused[j] || taken[j] == plain[j],
                    "j = {j}: {} is neither formula",
                    taken[j]
                );
            }
            #[cfg(target_arch = "x86_64")]
            if std::arch::is_x86_feature_detected!("avx2") && std::arch::is_x86_feature_detected!("fma") {
                assert_eq!(taken, fused, "AVX2 + FMA kernel, degree {}", D - 1);
            }
        }
        check([1.5e5, -2.0e3 / 1e3, 3.7e2 / 1e6, -1.1e1 / 1e9, 2.3 / 1e12]);
        check([1.5e5, -2.0e3 / 1e3, 3.7e2 / 1e6, -1.1e1 / 1e9]);
    }

    #[test]
    fn shifted_coefficients_are_the_polynomial_in_the_index() {
        // p(θ) at θ = a + b·j against its coefficients in j, for a quartic and a cubic (the
        // interpolants of Rodas5P and RODAS4), on the θ range of a step's instants.
        let c = [3.1e5, 2.0e4, -1.3e4, 4.1e3, -7.5e2];
        for (a, b, n) in [(0.0, 0.025, 41), (0.0137, 9.87e-4, 1001), (0.5, 0.5, 2), (0.93, 0.0, 1)] {
            for degree in [3, 4] {
                let c: Vec<f64> = c[..=degree].to_vec();
                let cubic = [c[0], c[1], c[2], c[3]];
                let candidates: Vec<Vec<f64>> = if degree == 4 {
                    vec![shifted([c[0], c[1], c[2], c[3], c[4]], a, b).to_vec()]
                } else {
                    vec![shifted(cubic, a, b).to_vec(), shifted_cubic(cubic, a, b).to_vec()]
                };
                for d in candidates {
                    for j in 0..n {
                        let (want, got) = (horner(&c, a + b * j as f64), horner(&d, j as f64));
                        assert!((got - want).abs() <= 1e-15 * 3.1e5, "a {a}, b {b}, j {j}: {got} vs {want}");
                    }
                }
            }
        }
    }

    #[test]
    fn short_runs_append_exactly_their_values_after_the_column() {
        // A step's instants rarely fill whole groups of lanes: every count from 0 to 9, onto
        // a column that already holds values and has no spare capacity.
        let d = [2.0, -1.0, 0.5, 0.25, -0.125];
        for n in 0..10 {
            let mut column = vec![7.0, 8.0, 9.0];
            column.shrink_to_fit();
            append_polynomial(&mut column, n, d, None);
            let mut fused = vec![7.0, 8.0, 9.0];
            append_polynomial_lanes(&mut fused, n, d, f64::mul_add, None);
            assert_eq!(column.len(), 3 + n, "{n} values");
            assert_eq!(column[..3], [7.0, 8.0, 9.0], "{n} values: the column's own untouched");
            for j in 0..n {
                let want = horner(&d, j as f64);
                assert!(
                    (column[3 + j] - want).abs() <= 1e-12,
                    "{n} values, j = {j}: {} vs {want}",
                    column[3 + j]
                );
            }
            #[cfg(target_arch = "x86_64")]
            if std::arch::is_x86_feature_detected!("avx2") && std::arch::is_x86_feature_detected!("fma") {
                assert_eq!(column, fused, "{n} values: the AVX2 kernel is the fused generic one");
            }
        }
    }
}
