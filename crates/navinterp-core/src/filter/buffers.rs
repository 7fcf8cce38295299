//! Large per-run buffers (the epochs, the smoother's links, the per-sample output) backed by huge
//! pages where the system offers them on request: a pass writes each of them once, front to back,
//! and with 4 kB pages the kernel's first-touch faults cost about a sixth of a pass (80 000 faults
//! for 10⁶ samples); with 2 MB pages 512 times fewer. Only advice: the contents and the size are
//! those of `Vec::with_capacity`, and where the advice is refused or unknown nothing changes.

/// Below this many bytes the advice is not worth a system call.
const MIN_BYTES: usize = 4 << 20;

/// `Vec::with_capacity(capacity)`, its storage advised to use transparent huge pages (Linux).
pub fn with_capacity<T>(capacity: usize) -> Vec<T> {
    let v = Vec::with_capacity(capacity);
    advise_huge(v.as_ptr() as usize, capacity.saturating_mul(std::mem::size_of::<T>()));
    v
}

#[cfg(target_os = "linux")]
fn advise_huge(addr: usize, bytes: usize) {
    const HUGE: usize = 2 << 20;
    if bytes < MIN_BYTES {
        return;
    }
    // the whole huge pages inside the allocation (madvise wants a page-aligned start)
    let start = addr.div_ceil(HUGE) * HUGE;
    let end = (addr + bytes) / HUGE * HUGE;
    if end > start {
        // SAFETY: the range lies inside an allocation this process owns and has not yet used;
        // MADV_HUGEPAGE changes neither its contents nor its mapping, only how it is backed.
        // A refusal (old kernel, THP disabled) returns an error that changes nothing: ignored.
        unsafe {
            libc::madvise(start as *mut libc::c_void, end - start, libc::MADV_HUGEPAGE);
        }
    }
}

#[cfg(not(target_os = "linux"))]
fn advise_huge(_addr: usize, _bytes: usize) {}

#[cfg(test)]
mod tests {
    #[test]
    fn a_large_advised_buffer_is_an_ordinary_vector() {
        let mut v: Vec<f64> = super::with_capacity(1 << 20);
        assert!(v.capacity() >= 1 << 20 && v.is_empty());
        v.extend((0..1 << 20).map(|i| i as f64));
        assert_eq!(v[12345], 12345.0);
        assert_eq!(v.iter().sum::<f64>(), ((1u64 << 20) * ((1 << 20) - 1) / 2) as f64);
        let small: Vec<u8> = super::with_capacity(10);
        assert!(small.capacity() >= 10);
    }
}
