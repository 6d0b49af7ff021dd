//! A check of an FMU's shared library before `dlopen` sees it. The dynamic loader maps the
//! segments that the program headers name; if the file is shorter than they say (a truncated
//! download, an archive cut short), touching the mapped pages past the end raises SIGBUS
//! inside `dlopen` and kills the host without a message. So the file header and every
//! program header are read first, and a binary that cannot be loaded into this process is
//! refused with a reason.
//!
//! Hand-written rather than with the `object` or `goblin` crate: only the ELF64 file header
//! and the program header table are read, at the fixed offsets of the System V ABI (gABI,
//! "ELF Header" and "Program Header"), which is some fifty lines; a general object-file
//! parser would add a large dependency to the import layer for them.

/// The `e_machine` of this process's architecture.
#[cfg(target_arch = "x86_64")]
const MACHINE: (u16, &str) = (62, "x86_64");
#[cfg(target_arch = "aarch64")]
const MACHINE: (u16, &str) = (183, "aarch64");
#[cfg(not(any(target_arch = "x86_64", target_arch = "aarch64")))]
const MACHINE: (u16, &str) = (0, "this architecture");

const HEADER_SIZE: usize = 64;
const PROGRAM_HEADER_SIZE: usize = 56;
const PT_LOAD: u32 = 1;

fn u16_at(bytes: &[u8], offset: usize) -> u16 {
    u16::from_le_bytes([bytes[offset], bytes[offset + 1]])
}

fn u32_at(bytes: &[u8], offset: usize) -> u32 {
    u32::from_le_bytes(bytes[offset..offset + 4].try_into().expect("4 bytes"))
}

fn u64_at(bytes: &[u8], offset: usize) -> u64 {
    u64::from_le_bytes(bytes[offset..offset + 8].try_into().expect("8 bytes"))
}

/// Checks that `bytes` (the whole file) is a little-endian ELF64 shared object for this
/// process's machine whose program header table, segments and section header table lie
/// inside the file; else says what is wrong.
pub(crate) fn check(bytes: &[u8]) -> Result<(), String> {
    let size = bytes.len() as u64;
    if bytes.len() < 4 || &bytes[..4] != b"\x7fELF" {
        return Err("is not an ELF file (no \\x7fELF magic at its start)".into());
    }
    if bytes.len() < HEADER_SIZE {
        return Err(format!(
            "is truncated: {size} bytes, shorter than an ELF64 file header"
        ));
    }
    match bytes[4] {
        2 => {}
        1 => return Err("is a 32-bit ELF file (ELFCLASS32); this process is 64-bit".into()),
        class => return Err(format!("has an unknown ELF class {class}")),
    }
    if bytes[5] != 1 {
        return Err("is a big-endian ELF file; this process is little-endian".into());
    }
    let machine = u16_at(bytes, 18);
    if machine != MACHINE.0 {
        return Err(format!(
            "is built for ELF machine {machine}, not {} ({}) of this process",
            MACHINE.1, MACHINE.0
        ));
    }
    let kind = u16_at(bytes, 16);
    if kind != 3 {
        return Err(format!(
            "is not a shared object (ELF type {kind}, a shared object is 3, ET_DYN)"
        ));
    }
    let phoff = u64_at(bytes, 32);
    let shoff = u64_at(bytes, 40);
    let phentsize = u16_at(bytes, 54);
    let phnum = u16_at(bytes, 56);
    let shentsize = u16_at(bytes, 58);
    let shnum = u16_at(bytes, 60);
    if phnum > 0 && usize::from(phentsize) != PROGRAM_HEADER_SIZE {
        return Err(format!(
            "has program headers of {phentsize} bytes, not the {PROGRAM_HEADER_SIZE} of ELF64"
        ));
    }
    let table_end = phoff.checked_add(u64::from(phnum) * PROGRAM_HEADER_SIZE as u64);
    if !matches!(table_end, Some(end) if end <= size) {
        return Err(format!(
            "is truncated: its program header table ends beyond the file's {size} bytes"
        ));
    }
    let mut loads = 0;
    for i in 0..usize::from(phnum) {
        let at = phoff as usize + i * PROGRAM_HEADER_SIZE;
        let (kind, offset, file_size) = (
            u32_at(bytes, at),
            u64_at(bytes, at + 8),
            u64_at(bytes, at + 32),
        );
        loads += usize::from(kind == PT_LOAD);
        match offset.checked_add(file_size) {
            Some(end) if end <= size => {}
            _ => {
                return Err(format!(
                    "is truncated: {} {i} covers bytes {offset}..{} of a file of {size} bytes",
                    if kind == PT_LOAD {
                        "loadable segment (PT_LOAD) of program header"
                    } else {
                        "the segment of program header"
                    },
                    offset.saturating_add(file_size)
                ))
            }
        }
    }
    if loads == 0 {
        return Err("has no loadable segment (PT_LOAD)".into());
    }
    if shoff != 0 {
        let end = shoff.checked_add(u64::from(shnum) * u64::from(shentsize));
        if !matches!(end, Some(end) if end <= size) {
            return Err(format!(
                "is truncated: its section header table ends beyond the file's {size} bytes"
            ));
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::check;

    /// This test binary itself is an ELF64 executable of this machine (type ET_DYN when built
    /// as a position-independent executable, as Rust does by default on Linux).
    fn own_binary() -> Vec<u8> {
        std::fs::read(std::env::current_exe().unwrap()).unwrap()
    }

    #[test]
    fn accepts_a_whole_binary_and_refuses_one_cut_short() {
        let bytes = own_binary();
        check(&bytes).unwrap();
        let half = &bytes[..bytes.len() / 2];
        let e = check(half).unwrap_err();
        assert!(e.starts_with("is truncated"), "{e}");
        let e = check(&bytes[..40]).unwrap_err();
        assert!(e.contains("shorter than an ELF64 file header"), "{e}");
    }

    #[test]
    fn refuses_other_files_classes_and_machines() {
        assert!(check(b"#!/bin/sh\n")
            .unwrap_err()
            .contains("not an ELF file"));
        let mut bytes = own_binary();
        bytes[4] = 1;
        assert!(check(&bytes).unwrap_err().contains("32-bit"));
        bytes[4] = 2;
        bytes[18..20].copy_from_slice(&40u16.to_le_bytes()); // EM_ARM
        let e = check(&bytes).unwrap_err();
        assert!(e.contains("ELF machine 40"), "{e}");
    }
}
