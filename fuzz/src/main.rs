//! `fuzz [--seconds N] [--seed S] [--stall-seconds N] [--iterations N] TARGET...`: mutation
//! fuzzing of the master's input parsers on the stable toolchain.
//!
//! Targets:
//! - `ssd`: `SystemDescription::parse`, as for a `.ssd` on disk and as for an `.ssp`'s
//!   SystemStructure.ssd (references confined to the archive);
//! - `model-description`: `ModelDescription::parse`;
//! - `archive`: `archive::extract` of a zip, then the parsers on the modelDescription.xml or
//!   SystemStructure.ssd it holds, as `Fmu::open` and `SystemDescription::open` do.
//!
//! The seed corpus is the shipped files (systems/, modelDescription/) and small archives
//! built from them. Each input is one to three stacked mutations of a seed: bit flips,
//! interesting bytes, deletions, truncation, splices from another seed, deep nesting,
//! repeated elements, XML tokens and hostile attribute values; archives are also rebuilt
//! entry by entry with hostile names (`..`, absolute, symbolic links, duplicates). The
//! random generator is SplitMix64 seeded by `--seed` and the target, so a seed always gives
//! the same inputs in the same order.
//!
//! The harness runs each target in a worker process (this binary with `--worker`) and
//! sends it one input at a time over a pipe. The worker catches panics in-process and
//! answers; the harness watches for three failures, saves the input under `target/fuzz/`
//! and exits non-zero: a panic, the worker's death (an abort such as a stack overflow, or
//! a signal), and an input that takes longer than the stall bound (the worker is then
//! killed). `fuzz --replay TARGET FILE` runs one saved input in-process.

use std::io::{BufReader, Cursor, Read, Write};
use std::panic::AssertUnwindSafe;
use std::path::{Path, PathBuf};
use std::process::{Child, ChildStdin, Command, ExitCode, Stdio};
use std::sync::mpsc;
use std::time::{Duration, Instant};

use cosim::SystemDescription;
use fmi2_import::{archive, Limits, ModelDescription};

/// Largest input fed to a target; mutations that would grow beyond are cut.
const MAX_INPUT: usize = 8 << 20;

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Target {
    Ssd,
    ModelDescription,
    Archive,
}

impl Target {
    fn parse(name: &str) -> Option<Target> {
        Some(match name {
            "ssd" => Target::Ssd,
            "model-description" => Target::ModelDescription,
            "archive" => Target::Archive,
            _ => return None,
        })
    }

    fn name(self) -> &'static str {
        match self {
            Target::Ssd => "ssd",
            Target::ModelDescription => "model-description",
            Target::Archive => "archive",
        }
    }

    fn extension(self) -> &'static str {
        match self {
            Target::Ssd => "ssd",
            Target::ModelDescription => "xml",
            Target::Archive => "zip",
        }
    }
}

/// SplitMix64: small, fast, and the same sequence on every machine.
struct Rng(u64);

impl Rng {
    fn next(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        z ^ (z >> 31)
    }

    /// Uniform in `0..n` (`n` > 0).
    fn below(&mut self, n: usize) -> usize {
        (self.next() % n as u64) as usize
    }

    fn chance(&mut self, percent: usize) -> bool {
        self.below(100) < percent
    }

    fn pick<'a, T>(&mut self, items: &'a [T]) -> &'a T {
        &items[self.below(items.len())]
    }
}

const TOKENS: &[&str] = &[
    "<",
    ">",
    "/>",
    "</",
    "=",
    "\"",
    "'",
    "&",
    "&amp;",
    "&lt;",
    "&#0;",
    "&#1;",
    "&#x1b;",
    "&#xFFFF;",
    "&#1114112;",
    "&unknown;",
    "<!--",
    "-->",
    "<![CDATA[",
    "]]>",
    "<?xml version=\"1.0\"?>",
    "<!DOCTYPE a [<!ENTITY e \"x\">]>",
    "xmlns:ssd=\"x\"",
    "xmlns=\"\"",
    ":",
    "ssd:",
    "\u{0}",
    "\u{1}",
    "\u{feff}",
    "\u{fffe}",
    "\r",
    "\t",
    "\n",
    "<ssd:Component name=\"x\" source=\"x.fmu\"/>",
    "<ssd:Connection startElement=\"a\" startConnector=\"b\" endElement=\"c\" endConnector=\"d\"/>",
    "<ssc:LinearTransformation factor=\"NaN\" offset=\"1e400\"/>",
    "<ssd:ParameterBinding source=\"../p.ssv\"/>",
    "<ssd:System name=\"n\">",
    "<ScalarVariable name=\"v\" valueReference=\"0\"><Real/></ScalarVariable>",
    "<ScalarVariable name=\"v\" valueReference=\"0\"><Real/><Integer/></ScalarVariable>",
    "<CoSimulation modelIdentifier=\"X\"/>",
    "<DefaultExperiment stopTime=\"x\"/>",
    "<ModelVariables>",
    "</ModelVariables>",
    "<Annotations>",
    "<VendorAnnotations>",
];

const VALUES: &[&str] = &[
    "",
    " ",
    "../../../../etc/passwd",
    "/etc/passwd",
    "file:///etc/passwd",
    "file://x/../..",
    "resources/../..",
    "C:\\x.fmu",
    "a\\..\\b",
    "NaN",
    "inf",
    "-0",
    "1e400",
    "-1",
    "4294967296",
    "18446744073709551616",
    "2.0",
    "3.0",
    "true",
    "1",
    "\u{0}",
    "%00",
    "x.fmu",
    "resources/x.fmu",
    "application/x-fmu-sharedlibrary",
    "input",
    "output",
    "parameter",
    "calculated",
    "exact",
];

fn insert(data: &mut Vec<u8>, at: usize, bytes: &[u8]) {
    let at = at.min(data.len());
    data.splice(at..at, bytes.iter().copied());
}

/// Offset just after a random `>` (a tag boundary), or a random offset when there is none.
fn tag_boundary(rng: &mut Rng, data: &[u8]) -> usize {
    if data.is_empty() {
        return 0;
    }
    let from = rng.below(data.len());
    match data[from..].iter().position(|&b| b == b'>') {
        Some(i) => from + i + 1,
        None => rng.below(data.len() + 1),
    }
}

/// One mutation of `data`; `other` is another seed to splice from.
fn mutate_once(rng: &mut Rng, data: &mut Vec<u8>, other: &[u8]) {
    let len = data.len();
    match rng.below(12) {
        0 if len > 0 => {
            for _ in 0..1 + rng.below(8) {
                let i = rng.below(data.len());
                data[i] ^= 1 << rng.below(8);
            }
        }
        1 if len > 0 => {
            let i = rng.below(len);
            data[i] = *rng.pick(&[
                0u8, 1, 0x1f, b'<', b'>', b'"', b'&', b'/', b':', 0x7f, 0x80, 0xff,
            ]);
        }
        2 if len > 0 => {
            let start = rng.below(len);
            let end = (start + 1 + rng.below((len / 4).max(1))).min(len);
            data.drain(start..end);
        }
        3 => data.truncate(rng.below(len + 1)),
        4 if !other.is_empty() => {
            let start = rng.below(other.len());
            let end = (start + 1 + rng.below(other.len() - start)).min(other.len());
            let at = rng.below(len + 1);
            insert(data, at, &other[start..end]);
        }
        5 => {
            // Deep nesting, balanced or not, around the limits.
            // A 150,000-deep nesting is rare: large inputs slow every target down.
            let depth = if rng.chance(3) {
                150_000
            } else {
                *rng.pick(&[10, 100, 999, 1000, 1001, 5000])
            };
            let at = tag_boundary(rng, data);
            let mut nest = "<a>".repeat(depth);
            if rng.chance(70) {
                nest.push_str(&"</a>".repeat(depth));
            }
            insert(data, at, nest.as_bytes());
        }
        6 if len > 0 => {
            // A repeated element: a whole tag copied many times.
            let from = rng.below(len);
            if let Some(open) = data[from..].iter().position(|&b| b == b'<') {
                let open = from + open;
                if let Some(close) = data[open..].iter().position(|&b| b == b'>') {
                    let tag = data[open..=open + close].to_vec();
                    let times = if rng.chance(3) {
                        80_000
                    } else {
                        *rng.pick(&[2, 10, 100, 1000])
                    };
                    let repeated = tag.repeat(times.min(MAX_INPUT / tag.len().max(1)));
                    insert(data, open, &repeated);
                }
            }
        }
        7 | 8 => {
            let at = rng.below(len + 1);
            insert(data, at, rng.pick(TOKENS).as_bytes());
        }
        9 if len > 0 => {
            // A hostile value in place of an attribute's.
            let from = rng.below(len);
            if let Some(q) = data[from..].iter().position(|&b| b == b'"') {
                let start = from + q + 1;
                if let Some(end) = data[start..].iter().position(|&b| b == b'"') {
                    let value = if rng.chance(5) {
                        "x".repeat(100_000)
                    } else {
                        rng.pick(VALUES).to_string()
                    };
                    data.splice(start..start + end, value.bytes());
                }
            }
        }
        10 if len > 0 => {
            // A range duplicated in place (overlapping structure).
            let start = rng.below(len);
            let end = (start + 1 + rng.below(256)).min(len);
            let copy = data[start..end].to_vec();
            insert(data, end, &copy);
        }
        _ => {
            let at = rng.below(len + 1);
            let c = rng.below(0x20) as u8;
            insert(data, at, &[c]);
        }
    }
    data.truncate(MAX_INPUT);
}

/// A mutated seed (for archives, sometimes an archive rebuilt from mutated entries).
fn generate(rng: &mut Rng, target: Target, seeds: &[Vec<u8>], texts: &[Vec<u8>]) -> Vec<u8> {
    if target == Target::Archive && rng.chance(40) {
        return hostile_archive(rng, texts);
    }
    let mut data = rng.pick(seeds).clone();
    let other = rng.pick(seeds).clone();
    for _ in 0..1 + rng.below(3) {
        mutate_once(rng, &mut data, &other);
    }
    data
}

/// A zip built entry by entry: names from a list of hostile and ordinary ones, contents
/// from the text seeds (mutated or not), directories and symbolic links among them.
fn hostile_archive(rng: &mut Rng, texts: &[Vec<u8>]) -> Vec<u8> {
    const NAMES: &[&str] = &[
        "modelDescription.xml",
        "SystemStructure.ssd",
        "binaries/linux64/X.so",
        "resources/x.fmu",
        "resources/p.ssv",
        "documentation/",
        "./",
        "../x",
        "a/../../x",
        "/abs",
        "\\x",
        "a\\b",
        "C:x",
        "",
        ".",
        "a/./b",
        "resources/",
        "modelDescription.xml",
        "x\u{0}y",
        "resources",
    ];
    let mut zip = zip::ZipWriter::new(Cursor::new(Vec::new()));
    let method = if rng.chance(50) {
        zip::CompressionMethod::Deflated
    } else {
        zip::CompressionMethod::Stored
    };
    let options = zip::write::SimpleFileOptions::default()
        .compression_method(method)
        .unix_permissions(*rng.pick(&[0o644, 0o755, 0o120777, 0o040755]));
    for _ in 0..1 + rng.below(6) {
        let name = *rng.pick(NAMES);
        // The writer refuses some names itself; those entries are simply left out.
        let _ = match rng.below(8) {
            0 => zip.add_directory(name, options),
            1 => zip.add_symlink(
                name,
                *rng.pick(&["/etc", "..", "../../x", "resources"]),
                options,
            ),
            _ => zip.start_file(name, options).and_then(|()| {
                let mut content = rng.pick(texts).clone();
                if rng.chance(50) {
                    let other = rng.pick(texts).clone();
                    mutate_once(rng, &mut content, &other);
                }
                zip.write_all(&content).map_err(zip::result::ZipError::Io)
            }),
        };
    }
    match zip.finish() {
        Ok(cursor) => cursor.into_inner(),
        Err(_) => Vec::new(),
    }
}

/// The shipped files of a kind, read from the workspace.
fn read_seeds(root: &Path, dirs: &[&str], extension: &str) -> Vec<Vec<u8>> {
    let mut files = Vec::new();
    for dir in dirs {
        if let Ok(entries) = std::fs::read_dir(root.join(dir)) {
            files.extend(
                entries
                    .flatten()
                    .map(|e| e.path())
                    .filter(|p| p.extension().is_some_and(|e| e == extension)),
            );
        }
    }
    files.sort();
    files.iter().filter_map(|p| std::fs::read(p).ok()).collect()
}

/// A zip of `entries` (name, content), deflated or stored.
fn zip_of(entries: &[(&str, &[u8])], deflate: bool) -> Vec<u8> {
    let mut zip = zip::ZipWriter::new(Cursor::new(Vec::new()));
    let method = if deflate {
        zip::CompressionMethod::Deflated
    } else {
        zip::CompressionMethod::Stored
    };
    let options = zip::write::SimpleFileOptions::default().compression_method(method);
    for (name, content) in entries {
        zip.start_file(*name, options).expect("zip entry");
        zip.write_all(content).expect("zip write");
    }
    zip.finish().expect("zip").into_inner()
}

struct Corpus {
    seeds: Vec<Vec<u8>>,
    /// The text seeds of every kind, for archive contents and splices.
    texts: Vec<Vec<u8>>,
}

fn corpus(root: &Path, target: Target) -> Corpus {
    let systems = read_seeds(root, &["systems", "systems/tests"], "ssd");
    let descriptions = read_seeds(root, &["modelDescription"], "xml");
    let mut texts = systems.clone();
    texts.extend(descriptions.iter().cloned());
    let seeds = match target {
        Target::Ssd => systems,
        Target::ModelDescription => descriptions,
        Target::Archive => {
            let mut archives = Vec::new();
            for (i, md) in descriptions.iter().enumerate() {
                let fmu = zip_of(
                    &[
                        ("modelDescription.xml", md),
                        ("binaries/linux64/X.so", b"\x7fELF not a library"),
                    ],
                    i % 2 == 0,
                );
                archives.push(fmu);
            }
            for (i, ssd) in systems.iter().enumerate() {
                let text = String::from_utf8_lossy(ssd).replace("../target/fmu/", "resources/");
                let fmu = archives.first().cloned().unwrap_or_default();
                archives.push(zip_of(
                    &[
                        ("SystemStructure.ssd", text.as_bytes()),
                        ("resources/AmbientProfile.fmu", &fmu),
                    ],
                    i % 2 == 1,
                ));
            }
            archives
        }
    };
    assert!(!seeds.is_empty(), "no seed files under {}", root.display());
    Corpus { seeds, texts }
}

/// Runs one input through `target`; `Ok` when the parser accepted it, `Err` when it refused
/// it with an error (both are fine: only a panic, abort or stall is a finding).
fn run_target(target: Target, input: &[u8], scratch: &Path) -> Result<(), String> {
    match target {
        Target::Ssd => {
            let text = String::from_utf8_lossy(input);
            // As inside an .ssp too (the shipped files' ../target/fmu sources are refused).
            let extracted = tempfile::tempdir_in(scratch).map_err(|e| e.to_string())?;
            let dir = extracted.path().to_path_buf();
            let _ = SystemDescription::parse(&text, "fuzz.ssp", dir, Some(extracted));
            SystemDescription::parse(&text, "fuzz.ssd", scratch.to_path_buf(), None)
                .map(drop)
                .map_err(|e| e.to_string())
        }
        Target::ModelDescription => {
            let text = String::from_utf8_lossy(input);
            ModelDescription::parse(&text, "fuzz.xml")
                .map(drop)
                .map_err(|e| e.to_string())
        }
        Target::Archive => {
            let path = scratch.join("input.zip");
            std::fs::write(&path, input).map_err(|e| e.to_string())?;
            let dest = tempfile::tempdir_in(scratch).map_err(|e| e.to_string())?;
            // Small limits: an input of a few kilobytes must not fill the disk.
            let limits = Limits {
                max_entries: 1_000,
                max_total_size: 64 << 20,
                max_ratio: 1_000,
                ratio_floor: 1 << 20,
            };
            archive::extract(&path, dest.path(), "fuzz.zip", limits).map_err(|e| e.to_string())?;
            let md = dest.path().join("modelDescription.xml");
            if let Ok(text) = std::fs::read_to_string(&md) {
                ModelDescription::parse(&text, "fuzz.zip: modelDescription.xml")
                    .map_err(|e| e.to_string())?;
            }
            let ssd = dest.path().join("SystemStructure.ssd");
            if let Ok(text) = std::fs::read_to_string(&ssd) {
                let dir = dest.path().to_path_buf();
                SystemDescription::parse(&text, "fuzz.ssp", dir, Some(dest))
                    .map_err(|e| e.to_string())?;
            }
            Ok(())
        }
    }
}

/// Answers of the worker, one byte per input.
const ACCEPTED: u8 = 0;
const REFUSED: u8 = 1;
const PANICKED: u8 = 2;

/// The worker: reads inputs (a little-endian u64 length, then the bytes) from stdin until
/// it closes, and answers each with one byte on stdout.
fn worker(target: Target) -> ExitCode {
    let scratch = tempfile::Builder::new()
        .prefix("thermoreg-fuzz-")
        .tempdir()
        .expect("scratch directory");
    let mut stdin = BufReader::new(std::io::stdin().lock());
    let mut stdout = std::io::stdout().lock();
    let mut input = Vec::new();
    loop {
        let mut len = [0u8; 8];
        if stdin.read_exact(&mut len).is_err() {
            return ExitCode::SUCCESS;
        }
        input.resize(u64::from_le_bytes(len) as usize, 0);
        stdin
            .read_exact(&mut input)
            .expect("input from the harness");
        let outcome = std::panic::catch_unwind(AssertUnwindSafe(|| {
            run_target(target, &input, scratch.path())
        }));
        let answer = match outcome {
            Ok(Ok(())) => ACCEPTED,
            Ok(Err(_)) => REFUSED,
            Err(_) => PANICKED,
        };
        if stdout
            .write_all(&[answer])
            .and_then(|()| stdout.flush())
            .is_err()
        {
            return ExitCode::FAILURE;
        }
    }
}

struct Options {
    seconds: f64,
    seed: u64,
    stall: Duration,
    iterations: Option<u64>,
    out: PathBuf,
    root: PathBuf,
}

struct Worker {
    child: Child,
    stdin: ChildStdin,
    answers: mpsc::Receiver<u8>,
}

fn spawn_worker(target: Target) -> Worker {
    let exe = std::env::current_exe().expect("the harness's own path");
    let mut child = Command::new(exe)
        .args(["--worker", target.name()])
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .spawn()
        .expect("a worker process");
    let stdin = child.stdin.take().expect("worker stdin");
    let mut stdout = child.stdout.take().expect("worker stdout");
    let (send, answers) = mpsc::channel();
    std::thread::spawn(move || {
        let mut byte = [0u8];
        while stdout.read_exact(&mut byte).is_ok() {
            if send.send(byte[0]).is_err() {
                break;
            }
        }
    });
    Worker {
        child,
        stdin,
        answers,
    }
}

/// Fuzzes one target; `Err` describes the finding (its input is saved).
fn fuzz(target: Target, options: &Options) -> Result<(), String> {
    let corpus = corpus(&options.root, target);
    let mut rng = Rng(options.seed ^ (target as u64 + 1).wrapping_mul(0x2545_f491_4f6c_dd1d));
    let mut worker = spawn_worker(target);
    let started = Instant::now();
    let deadline = Duration::from_secs_f64(options.seconds);
    let (mut count, mut accepted, mut bytes, mut largest) = (0u64, 0u64, 0u64, 0usize);
    let mut slowest = (Duration::ZERO, 0u64, 0usize);
    let mut slowest_input = Vec::new();
    // The seeds themselves first, unmutated: they must all pass.
    let mut pending: Vec<Vec<u8>> = corpus.seeds.iter().rev().cloned().collect();
    while started.elapsed() < deadline && options.iterations.map_or(true, |n| count < n) {
        let input = pending
            .pop()
            .unwrap_or_else(|| generate(&mut rng, target, &corpus.seeds, &corpus.texts));
        let iteration = count;
        count += 1;
        bytes += input.len() as u64;
        largest = largest.max(input.len());
        let sent = Instant::now();
        let written = worker
            .stdin
            .write_all(&(input.len() as u64).to_le_bytes())
            .and_then(|()| worker.stdin.write_all(&input))
            .and_then(|()| worker.stdin.flush());
        let answer = match written {
            Ok(()) => worker.answers.recv_timeout(options.stall),
            Err(_) => Err(mpsc::RecvTimeoutError::Disconnected),
        };
        let took = sent.elapsed();
        if took > slowest.0 {
            slowest = (took, iteration, input.len());
            slowest_input = input.clone();
        }
        let finding = match answer {
            Ok(ACCEPTED) => {
                accepted += 1;
                None
            }
            Ok(REFUSED) => None,
            Ok(_) => Some("panicked (its message is above)".to_string()),
            Err(mpsc::RecvTimeoutError::Timeout) => {
                // The worker is ours; it is stopped by its own handle.
                let _ = worker.child.kill();
                let _ = worker.child.wait();
                Some(format!(
                    "stalled: no answer within {:.3} s",
                    options.stall.as_secs_f64()
                ))
            }
            Err(mpsc::RecvTimeoutError::Disconnected) => {
                let status = worker.child.wait().map(|s| s.to_string());
                Some(format!(
                    "killed the worker ({}): an abort, such as a stack overflow",
                    status.unwrap_or_else(|e| e.to_string())
                ))
            }
        };
        if let Some(what) = finding {
            std::fs::create_dir_all(&options.out).map_err(|e| e.to_string())?;
            let saved = options.out.join(format!(
                "{}-seed{}-{iteration}.{}",
                target.name(),
                options.seed,
                target.extension()
            ));
            std::fs::write(&saved, &input).map_err(|e| e.to_string())?;
            return Err(format!(
                "{}: input #{iteration} ({} bytes) {what}; saved as {} (replay: fuzz --replay {} {})",
                target.name(),
                input.len(),
                saved.display(),
                target.name(),
                saved.display()
            ));
        }
    }
    drop(worker.stdin);
    let _ = worker.child.wait();
    let elapsed = started.elapsed().as_secs_f64();
    // The slowest input is kept for a look at where the time goes (--replay).
    let slowest_file = options.out.join(format!(
        "{}-seed{}-slowest.{}",
        target.name(),
        options.seed,
        target.extension()
    ));
    std::fs::create_dir_all(&options.out)
        .and_then(|()| std::fs::write(&slowest_file, &slowest_input))
        .map_err(|e| format!("{}: {e}", slowest_file.display()))?;
    println!(
        "{}: {count} inputs in {elapsed:.1} s ({:.0}/s, {:.1} MB), {accepted} accepted, largest {} bytes, slowest {:.3} s (#{}, {} bytes, saved as {}): no panic, abort or stall",
        target.name(),
        count as f64 / elapsed,
        bytes as f64 / 1e6,
        largest,
        slowest.0.as_secs_f64(),
        slowest.1,
        slowest.2,
        slowest_file.display()
    );
    Ok(())
}

const USAGE: &str = "usage: fuzz [--seconds N] [--seed S] [--stall-seconds N] [--iterations N] [--out DIR] [--root DIR] TARGET...
       fuzz --replay TARGET FILE
targets: ssd, model-description, archive (default: all)";

fn main() -> ExitCode {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let target_of =
        |name: &str| Target::parse(name).ok_or_else(|| format!("unknown target '{name}'\n{USAGE}"));
    let result = (|| -> Result<ExitCode, String> {
        match args.first().map(String::as_str) {
            Some("--worker") => {
                return Ok(worker(target_of(args.get(1).ok_or(USAGE)?)?));
            }
            Some("--replay") => {
                let (Some(target), Some(file)) = (args.get(1), args.get(2)) else {
                    return Err(USAGE.into());
                };
                let target = target_of(target)?;
                let input = std::fs::read(file).map_err(|e| format!("{file}: {e}"))?;
                let scratch = tempfile::tempdir().map_err(|e| e.to_string())?;
                let started = Instant::now();
                let outcome = run_target(target, &input, scratch.path());
                println!("{outcome:?} in {:.3} s", started.elapsed().as_secs_f64());
                return Ok(ExitCode::SUCCESS);
            }
            _ => {}
        }
        let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("..");
        let mut options = Options {
            seconds: 60.0,
            seed: 8,
            stall: Duration::from_secs(10),
            iterations: None,
            out: root.join("target/fuzz"),
            root,
        };
        let mut targets = Vec::new();
        let mut args = args.iter();
        while let Some(arg) = args.next() {
            let mut value = || {
                args.next()
                    .ok_or_else(|| format!("{arg} needs a value\n{USAGE}"))
            };
            let number = |v: &String| {
                v.parse::<f64>()
                    .map_err(|_| format!("{arg} {v}: not a number"))
            };
            match arg.as_str() {
                "--seconds" => options.seconds = number(value()?)?,
                "--seed" => options.seed = number(value()?)? as u64,
                "--stall-seconds" => options.stall = Duration::from_secs_f64(number(value()?)?),
                "--iterations" => options.iterations = Some(number(value()?)? as u64),
                "--out" => options.out = PathBuf::from(value()?),
                "--root" => options.root = PathBuf::from(value()?),
                "-h" | "--help" => {
                    println!("{USAGE}");
                    return Ok(ExitCode::SUCCESS);
                }
                name => targets.push(target_of(name)?),
            }
        }
        if targets.is_empty() {
            targets = vec![Target::Ssd, Target::ModelDescription, Target::Archive];
        }
        let mut failed = false;
        for target in targets {
            if let Err(finding) = fuzz(target, &options) {
                eprintln!("fuzz: {finding}");
                failed = true;
            }
        }
        Ok(if failed {
            ExitCode::FAILURE
        } else {
            ExitCode::SUCCESS
        })
    })();
    result.unwrap_or_else(|message| {
        eprintln!("fuzz: {message}");
        ExitCode::from(2)
    })
}
