//! `cargo bench -p fmi2-import --bench model_description`: parsing a model description of
//! 10^5 variables (about 19 MB, the size of large real FMUs'), generated here from the
//! shipped ThermalPlant.xml. The target is below 1 s; the benchmark fails above
//! it. Best and median of five parses, in wall time and in the CPU time of the process
//! (from /proc/self/stat, 10 ms resolution): on a shared, loaded machine the wall time
//! measures the neighbours too, so the limit is checked on the CPU time where Linux gives
//! it. (With the line counted from byte 0 at every event, the same file took far longer:
//! 80,000 elements alone took 29 s.)

use std::time::Instant;

use fmi2_import::ModelDescription;

const VARIABLES: usize = 100_000;
const LIMIT_S: f64 = 1.0;

/// CPU time (user + system) of this process so far, in seconds, on Linux.
fn cpu_seconds() -> Option<f64> {
    let stat = std::fs::read_to_string("/proc/self/stat").ok()?;
    // Fields after the command name (which is in parentheses and may hold spaces): utime
    // and stime are the 12th and 13th, in clock ticks (100 per second on Linux).
    let fields: Vec<&str> = stat.rsplit_once(')')?.1.split_whitespace().collect();
    let ticks: f64 = fields.get(11)?.parse::<f64>().ok()? + fields.get(12)?.parse::<f64>().ok()?;
    Some(ticks / 100.0)
}

fn main() {
    let base = include_str!("../../modelDescription/ThermalPlant.xml");
    let mut variables = String::new();
    for i in 0..VARIABLES {
        variables.push_str(&format!(
            "    <ScalarVariable name=\"x{i}\" valueReference=\"{}\" causality=\"local\" variability=\"continuous\" description=\"state {i}\">\n      <Real start=\"{i}.5\" unit=\"V\"/>\n    </ScalarVariable>\n",
            i + 1000
        ));
    }
    let text = base.replace(
        "<ModelVariables>",
        &format!("<ModelVariables>\n{variables}"),
    );
    let mut wall = Vec::new();
    let mut cpu = Vec::new();
    for _ in 0..5 {
        let (start, cpu_start) = (Instant::now(), cpu_seconds());
        let md = ModelDescription::parse(&text, "bench.xml").expect("a valid description");
        wall.push(start.elapsed().as_secs_f64());
        cpu.extend(cpu_start.zip(cpu_seconds()).map(|(a, b)| b - a));
        assert!(md.variables.len() > VARIABLES);
    }
    wall.sort_by(f64::total_cmp);
    cpu.sort_by(f64::total_cmp);
    print!(
        "modelDescription.xml with {VARIABLES} variables ({:.1} MB): wall best {:.3} s, median {:.3} s",
        text.len() as f64 / 1e6,
        wall[0],
        wall[2]
    );
    if !cpu.is_empty() {
        print!("; CPU best {:.2} s, median {:.2} s", cpu[0], cpu[2]);
    }
    println!(" (limit {LIMIT_S} s)");
    let checked = if cpu.is_empty() { wall[0] } else { cpu[0] };
    if checked > LIMIT_S {
        eprintln!("slower than the limit of {LIMIT_S} s");
        std::process::exit(1);
    }
}
