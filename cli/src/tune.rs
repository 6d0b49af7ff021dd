//! `thermoreg tune`: the tuned feedforward gain K = alpha/c, printed by [`print_tuning`],
//! and with `--write-system FILE` written into SSP system files as the regulator's K binding.
//! That is how `systems/thermoregulator.ssd` gets its K (DESIGN.md 3.6: the tuned value is
//! derived, never typed in): `thermoreg tune --write-system systems/thermoregulator.ssd`.

use std::fs;
use std::path::PathBuf;

use clap::Args;

use super::progress::Bars;
use super::reproduce::{self, StudyOptions};
use super::CliResult;
use thermoreg::averaged::{self, Tuning};
use thermoreg::RegulatorParams;
use thermoreg_studies::reproduce as study;

#[derive(Debug, Args)]
pub struct TuneArgs {
    /// Print the result as JSON (t_set_c, slope_u_per_degc, c_per_s, k_tuned, ...).
    #[arg(long)]
    pub json: bool,
    /// Write the tuned K into this SSP system file (may be repeated): the value of the
    /// `K` parameter bound on its SpikingRegulator component, in the shortest decimal that
    /// reads back as the same f64. Nothing else of the file changes. The FMUs of a system
    /// run Table I of the paper, so this refuses --params.
    #[arg(long, value_name = "FILE")]
    pub write_system: Vec<PathBuf>,
    #[command(flatten)]
    pub study: StudyOptions,
}

pub fn run(args: TuneArgs) -> CliResult {
    if !args.write_system.is_empty() && args.study.params.is_some() {
        return Err(
            "--write-system writes the K of the FMUs' default parameters (Table I); \
                    it cannot be combined with --params"
                .into(),
        );
    }
    // Read every file before the study runs, so that a wrong path fails at once.
    let texts = args
        .write_system
        .iter()
        .map(|p| fs::read_to_string(p).map_err(|e| format!("{}: {e}", p.display())))
        .collect::<Result<Vec<_>, _>>()?;
    // One measurement of u~ serves the printout and the written systems: with
    // --write-system the parameters are Table I's (refused above otherwise).
    let (regulator, plant) = reproduce::load_params(args.study.params.as_deref())?;
    let (_, tuning) = study::measure_ubar(
        &regulator,
        &plant,
        args.study.ubar_sample_dt,
        args.study.fit_half_width,
        &mut Bars::default(),
    )?;
    print_tuning(&tuning, &regulator, args.json)?;
    for (path, text) in args.write_system.iter().zip(texts) {
        let (written, old) = set_regulator_k(&text, tuning.k_tuned)
            .map_err(|e| format!("{}: {e}", path.display()))?;
        if written != text {
            fs::write(path, written).map_err(|e| format!("{}: {e}", path.display()))?;
        }
        // stderr: with --json, stdout stays one JSON document.
        eprintln!(
            "{}: regulator K = {} (was {old})",
            path.display(),
            tuning.k_tuned
        );
    }
    Ok(())
}

/// The tuning on stdout: one JSON document with `--json`, else four lines.
fn print_tuning(t: &Tuning, regulator: &RegulatorParams, json: bool) -> CliResult {
    let crossing = averaged::gate_crossing(regulator, 0.0, 100.0);
    if json {
        let mut v = serde_json::to_value(t)?;
        v["gate_crossing_c"] = serde_json::json!(crossing);
        println!("{}", serde_json::to_string_pretty(&v)?);
    } else {
        println!(
            "T_set = {:.3} degC (zero of u~; V_G1 = V_G2 at {:.3} degC)",
            t.t_set_c,
            crossing.unwrap_or(f64::NAN)
        );
        println!(
            "slope of u~ = {:.5} V/degC (fit over |T - T_set| <= {} degC; local {:.5})",
            t.slope_u_per_degc, t.fit_half_width, t.local_slope_u_per_degc
        );
        println!("c = {:.4} 1/s", t.c_per_s);
        println!(
            "K = alpha/c = {:.4}   (the paper quotes K = {}; DESIGN.md 3.6)",
            t.k_tuned, t.k_paper
        );
    }
    Ok(())
}

/// The opening of the K binding in the form the shipped systems write it.
const K_BINDING: &str = r#"<ssv:Parameter name="K"><ssv:Real value=""#;

/// `text` with the value of the K binding of every SpikingRegulator component replaced by `k`,
/// and the old value (of the last one). A textual edit, so that comments and layout stay; it
/// expects each such component to bind K exactly once, in the form of [`K_BINDING`].
fn set_regulator_k(text: &str, k: f64) -> Result<(String, String), String> {
    let mut out = String::with_capacity(text.len());
    let mut rest = text;
    let mut old = None;
    while let Some(start) = rest.find("<ssd:Component ") {
        let len = rest[start..]
            .find("</ssd:Component>")
            .ok_or("an ssd:Component is not closed")?;
        let component = &rest[start..start + len];
        out.push_str(&rest[..start]);
        let head = &component[..component.find('>').unwrap_or(component.len())];
        if head.contains("SpikingRegulator.fmu\"") {
            let name = attribute(head, "name").unwrap_or("?");
            let at = match component.matches(K_BINDING).count() {
                1 => component.find(K_BINDING).unwrap_or(0) + K_BINDING.len(),
                0 => {
                    return Err(format!(
                        "component {name} binds no K (expected {K_BINDING}...)"
                    ))
                }
                n => return Err(format!("component {name} binds K {n} times")),
            };
            let end = at + component[at..].find('"').ok_or("unterminated K value")?;
            old = Some(component[at..end].to_string());
            out.push_str(&component[..at]);
            out.push_str(&k.to_string());
            out.push_str(&component[end..]);
        } else {
            out.push_str(component);
        }
        rest = &rest[start + len..];
    }
    out.push_str(rest);
    let old = old.ok_or("no component's source is a SpikingRegulator.fmu")?;
    Ok((out, old))
}

fn attribute<'a>(head: &'a str, name: &str) -> Option<&'a str> {
    let key = format!(" {name}=\"");
    let at = head.find(&key)? + key.len();
    Some(&head[at..at + head[at..].find('"')?])
}

#[cfg(test)]
mod tests {
    use super::*;

    const SYSTEM: &str = concat!(
        "<!-- K = 0.9 in a comment stays -->\n",
        r#"<ssd:Component name="other" source="x/ThermalPlant.fmu">"#,
        r#"<ssv:Parameter name="K"><ssv:Real value="1"/></ssv:Parameter></ssd:Component>"#,
        "\n",
        r#"<ssd:Component name="regulator" source="../target/fmu/SpikingRegulator.fmu">"#,
        r#"<ssv:Parameter name="K"><ssv:Real value="0.9"/></ssv:Parameter></ssd:Component>"#,
        "\n"
    );

    #[test]
    fn only_the_regulators_k_changes_and_reads_back_exactly() {
        let k = 6.136411474315018_f64;
        let (out, old) = set_regulator_k(SYSTEM, k).unwrap();
        assert_eq!(old, "0.9");
        assert_eq!(
            out,
            SYSTEM.replace(r#"value="0.9""#, r#"value="6.136411474315018""#)
        );
        assert_eq!("6.136411474315018".parse::<f64>().unwrap(), k);
        // Writing the same value again changes nothing.
        assert_eq!(set_regulator_k(&out, k).unwrap().0, out);
    }

    #[test]
    fn a_system_without_a_bound_k_is_refused() {
        let no_k = SYSTEM.replace(
            r#"name="K"><ssv:Real value="0.9""#,
            r#"name="R1"><ssv:Real value="1""#,
        );
        let e = set_regulator_k(&no_k, 1.0).unwrap_err();
        assert!(e.contains("component regulator binds no K"), "{e}");
        let no_regulator = SYSTEM.replace("SpikingRegulator", "Other");
        assert!(set_regulator_k(&no_regulator, 1.0)
            .unwrap_err()
            .contains("no component"));
    }
}
