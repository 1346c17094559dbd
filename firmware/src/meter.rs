//! Exact instruction counts under `qemu-system-arm -icount shift=0`.
//!
//! With `-icount shift=0,align=off,sleep=off` QEMU's virtual clock advances by
//! exactly 1 ns per executed guest instruction and by nothing else, and every
//! read of a device register sees the clock at that instruction. The mps2
//! boards clock the SysTick (processor clock source) at 25 MHz, so SysTick's
//! current-value register `SYST_CVR` steps every [`PERIOD`] = 40 instructions.
//! (QEMU implements no DWT cycle counter.) One 40-instruction tick is too
//! coarse for a single update, so each measurement point is pinned to the
//! instruction:
//!
//! 1. *coarse*: a 4-instruction loop polls `SYST_CVR` until it changes; the
//!    load that sees the new value is 0..=3 instructions after the tick edge
//!    (`δ`);
//! 2. *vernier*: a fixed straight run of 33 `nop`s then puts three probe loads
//!    at 37, 38 and 39 instructions after that load; the next edge is 40 − δ
//!    instructions after it, so the number of probes that already see the next
//!    value is exactly δ;
//! 3. the end point also counts its coarse-loop iterations `n` (4
//!    instructions each), which it subtracts.
//!
//! So a region costs `40 · Δticks + δ_end − δ_start − 4 · n_end` plus a
//! constant, which [`Meter::new`] measures on an empty region and subtracts.
//! [`Meter::self_test`] checks the result against runs of exactly N `nop`s.
//! Outside QEMU's icount mode (on real silicon) the same code measures
//! something else: use the DWT cycle counter there.

use core::arch::asm;
use core::ptr::{read_volatile, write_volatile};

/// Instructions per SysTick step (25 MHz SysTick, 1 instruction per ns).
pub const PERIOD: u32 = 40;
const SYST_CSR: *mut u32 = 0xE000_E010 as *mut u32;
const SYST_RVR: *mut u32 = 0xE000_E014 as *mut u32;
const SYST_CVR: *mut u32 = 0xE000_E018 as *mut u32;
const MASK: u32 = 0x00FF_FFFF;
/// Below this counter value (≈ 4·10⁷ instructions before the wrap) the
/// counter is restarted before a measurement, so no measurement spans a wrap.
const REARM_BELOW: u32 = 0x0010_0000;

/// One pinned measurement point.
#[derive(Clone, Copy, Debug)]
pub struct Point {
    value: u32,
    probes: [u32; 3],
    iterations: u32,
}

impl Point {
    /// Instructions between the tick edge and the load that saw it.
    fn delta(&self) -> u32 {
        self.probes.iter().filter(|p| **p != self.value).count() as u32
    }
    /// The probes must be monotone: once one sees the next tick, the later do.
    fn consistent(&self) -> bool {
        let seen = self.probes.map(|p| p != self.value);
        (!seen[0] || seen[1]) && (!seen[1] || seen[2])
    }
}

/// Poll the counter until it steps, then run the vernier (see the module docs).
#[inline(always)]
fn pin() -> Point {
    let (value, p1, p2, p3, iterations): (u32, u32, u32, u32, u32);
    // SAFETY: reads of the SysTick current-value register, which always exists
    // on an Armv7-M core; no memory of the program is touched.
    unsafe {
        asm!(
            "ldr {old}, [{cvr}]",
            "movs {n}, #0",
            "2:",
            "ldr {v}, [{cvr}]",
            "adds {n}, #1",
            "cmp {v}, {old}",
            "beq 2b",
            ".rept 33",
            "nop",
            ".endr",
            "ldr {p1}, [{cvr}]",
            "ldr {p2}, [{cvr}]",
            "ldr {p3}, [{cvr}]",
            cvr = in(reg) SYST_CVR,
            old = out(reg) _,
            v = out(reg) value,
            n = out(reg) iterations,
            p1 = out(reg) p1,
            p2 = out(reg) p2,
            p3 = out(reg) p3,
            options(nostack),
        );
    }
    Point {
        value,
        probes: [p1, p2, p3],
        iterations,
    }
}

/// Start point: re-arm the counter if it is close to wrapping, then pin.
#[inline(never)]
fn start_point() -> Point {
    // SAFETY: SysTick registers (see `pin`).
    unsafe {
        if read_volatile(SYST_CVR) & MASK < REARM_BELOW {
            // Any write clears the counter; it reloads to RVR on the next step.
            write_volatile(SYST_CVR, 0);
        }
    }
    pin()
}

/// End point: pin first, everything else after.
#[inline(never)]
fn end_point() -> Point {
    pin()
}

fn raw(s: &Point, e: &Point) -> i64 {
    let ticks = (s.value.wrapping_sub(e.value) & MASK) as i64;
    ticks * PERIOD as i64 + e.delta() as i64 - s.delta() as i64 - 4 * e.iterations as i64
}

/// The instruction meter (SysTick under QEMU icount).
#[derive(Debug)]
pub struct Meter {
    offset: i64,
    /// Measurements whose probes were not monotone (must stay 0).
    pub anomalies: u32,
    /// Measurements that came out negative (must stay 0).
    pub negative: u32,
}

impl Meter {
    /// Start SysTick (processor clock, no interrupt, 24-bit reload) and
    /// measure the cost of an empty region. `None` when the counter does not
    /// move (no SysTick clock): the measurement loops would never end.
    pub fn new() -> Option<Self> {
        // SAFETY: SysTick configuration; its interrupt stays disabled.
        unsafe {
            write_volatile(SYST_CSR, 0);
            write_volatile(SYST_RVR, MASK);
            write_volatile(SYST_CVR, 0);
            write_volatile(SYST_CSR, 0b101); // CLKSOURCE = processor, ENABLE
        }
        if !Self::running() {
            return None;
        }
        let mut m = Meter {
            offset: 0,
            anomalies: 0,
            negative: 0,
        };
        let mut first = None;
        for _ in 0..16 {
            let s = start_point();
            let e = end_point();
            let r = raw(&s, &e);
            if !s.consistent() || !e.consistent() {
                m.anomalies += 1;
            }
            match first {
                None => first = Some(r),
                Some(f) if f != r => m.anomalies += 1,
                Some(_) => {}
            }
        }
        m.offset = first.unwrap_or(0);
        Some(m)
    }

    /// Whether the SysTick counter moves at all.
    fn running() -> bool {
        // SAFETY: SysTick reads.
        let (a, b) = unsafe {
            let a = read_volatile(SYST_CVR);
            for _ in 0..1000 {
                core::hint::spin_loop();
            }
            (a, read_volatile(SYST_CVR))
        };
        a != b
    }

    /// The constant subtracted from every measurement (empty region).
    pub fn offset(&self) -> i64 {
        self.offset
    }

    fn finish(&mut self, s: &Point, e: &Point) -> u32 {
        if !s.consistent() || !e.consistent() {
            self.anomalies += 1;
        }
        let r = raw(s, e) - self.offset;
        if r < 0 {
            self.negative += 1;
            0
        } else {
            r as u32
        }
    }

    /// Measure calls of functions that run exactly N `nop`s; returns
    /// `(N, measured)` pairs, which must all differ by the same constant (the
    /// `bl` and `bx lr` around the run: 2).
    pub fn self_test(&mut self) -> [(u32, u32); 6] {
        macro_rules! run {
            ($n:literal) => {{
                #[inline(never)]
                fn sled() {
                    // SAFETY: a run of nops.
                    unsafe {
                        asm!(
                            concat!(".rept ", $n),
                            "nop",
                            ".endr",
                            options(nomem, nostack, preserves_flags)
                        )
                    };
                }
                let s = start_point();
                sled();
                let e = end_point();
                ($n, self.finish(&s, &e))
            }};
        }
        [run!(1), run!(2), run!(3), run!(39), run!(41), run!(1000)]
    }

    /// Measure `f(x)` for each input: count, sum, min, max of the costs.
    pub fn each<X: Copy, Y>(&mut self, inputs: &[X], f: fn(X) -> Y) -> cascade_ahrs_replay::Stats {
        let mut st = cascade_ahrs_replay::Stats::default();
        for x in inputs {
            let x = core::hint::black_box(*x);
            let s = start_point();
            let y = f(x);
            let e = end_point();
            core::hint::black_box(y);
            st.add(self.finish(&s, &e));
        }
        st
    }
}

impl cascade_ahrs_replay::Meter for Meter {
    type Mark = Point;
    #[inline(always)]
    fn start(&mut self) -> Point {
        start_point()
    }
    #[inline(always)]
    fn stop(&mut self, mark: Point) -> u32 {
        let e = end_point();
        self.finish(&mark, &e)
    }
}
