//! Flushing subnormal numbers to zero on the threads that step a model.
//!
//! Ahead of a wave front the fields decay through the subnormal range (below
//! 2.2e-308 in `f64`, 1.2e-38 in `f32`), where every operation on x86 takes a
//! microcode assist of a hundred cycles or more: measured here, a run's first
//! thousands of steps went 1.2x to 1.8x slower for it. Values that small carry no
//! physics, so the command line sets the CPU's flush-to-zero and
//! denormals-are-zero modes on its threads (`--keep-subnormals` leaves them off).
//! Library users and the tests keep the IEEE default.

/// Sets flush-to-zero and denormals-are-zero on the calling thread. Returns whether
/// this CPU has them (x86-64 MXCSR bits 15 and 6, AArch64 FPCR.FZ).
pub fn flush_to_zero() -> bool {
    #[cfg(target_arch = "x86_64")]
    {
        let mut csr: u32 = 0;
        // SAFETY: stmxcsr/ldmxcsr read and write the SSE control register of this
        // thread through a valid pointer to a local; setting FTZ and DAZ changes
        // only how subnormal results and operands are treated.
        unsafe {
            std::arch::asm!("stmxcsr [{}]", in(reg) &mut csr, options(nostack));
            csr |= (1 << 15) | (1 << 6);
            std::arch::asm!("ldmxcsr [{}]", in(reg) &csr, options(nostack));
        }
        true
    }
    #[cfg(target_arch = "aarch64")]
    {
        // SAFETY: reads and writes this thread's floating-point control register;
        // bit 24 (FZ) flushes subnormals to zero.
        unsafe {
            let mut fpcr: u64;
            std::arch::asm!("mrs {}, fpcr", out(reg) fpcr, options(nomem, nostack));
            fpcr |= 1 << 24;
            std::arch::asm!("msr fpcr, {}", in(reg) fpcr, options(nomem, nostack));
        }
        true
    }
    #[cfg(not(any(target_arch = "x86_64", target_arch = "aarch64")))]
    {
        false
    }
}

/// Whether the calling thread flushes subnormals to zero.
pub fn flushing() -> bool {
    #[cfg(target_arch = "x86_64")]
    {
        let mut csr: u32 = 0;
        // SAFETY: stmxcsr stores the SSE control register into a valid local.
        unsafe { std::arch::asm!("stmxcsr [{}]", in(reg) &mut csr, options(nostack)) };
        csr & (1 << 15) != 0
    }
    #[cfg(target_arch = "aarch64")]
    {
        let fpcr: u64;
        // SAFETY: reads this thread's floating-point control register.
        unsafe { std::arch::asm!("mrs {}, fpcr", out(reg) fpcr, options(nomem, nostack)) };
        fpcr & (1 << 24) != 0
    }
    #[cfg(not(any(target_arch = "x86_64", target_arch = "aarch64")))]
    {
        false
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_subnormal_result_becomes_zero_on_a_flushed_thread_only() {
        // black_box keeps the product from being folded at compile time.
        let tiny = std::hint::black_box(1e-300f64);
        let small = std::hint::black_box(1e-10f64);
        let plain = std::thread::spawn(move || tiny * small).join().unwrap();
        assert!(
            plain > 0.0 && plain < f64::MIN_POSITIVE,
            "IEEE default: {plain:e}"
        );
        let flushed = std::thread::spawn(move || {
            assert!(!flushing());
            let on = flush_to_zero();
            assert_eq!(flushing(), on);
            (on, tiny * small)
        })
        .join()
        .unwrap();
        if flushed.0 {
            assert_eq!(flushed.1, 0.0);
        }
    }
}
