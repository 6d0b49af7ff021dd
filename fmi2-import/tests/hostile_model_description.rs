//! Large and deep model descriptions: parsing is linear in the size
//! and does not recurse on the nesting depth.

use std::time::{Duration, Instant};

use fmi2_import::ModelDescription;

const BASE: &str = include_str!("../../modelDescription/ThermalPlant.xml");

/// An upper bound that only catches a stall: the linear parse of these files takes well under
/// a second, the quadratic one took 33 s for 80,000 `<Tool/>` elements.
const STALL: Duration = Duration::from_secs(20);

fn with_annotations(inside: &str) -> String {
    BASE.replace(
        "<ModelVariables>",
        &format!("<VendorAnnotations>{inside}</VendorAnnotations>\n  <ModelVariables>"),
    )
}

#[test]
fn eighty_thousand_tool_elements_parse_in_linear_time() {
    let text = with_annotations(&"<Tool name=\"t\"/>\n".repeat(80_000));
    let start = Instant::now();
    let md = ModelDescription::parse(&text, "tools.xml").unwrap();
    let took = start.elapsed();
    eprintln!(
        "80,000 <Tool/> ({} bytes): parsed in {:.3} s",
        text.len(),
        took.as_secs_f64()
    );
    assert!(took < STALL, "{took:?}");
    // The variables after them still carry their lines.
    let first = BASE
        .lines()
        .position(|l| l.contains("name=\"V_out\""))
        .unwrap()
        + 1;
    // 80,000 lines of tools and the one that closes the annotations.
    assert_eq!(md.variable("V_out").unwrap().line, first + 80_001);
}

#[test]
fn nesting_150000_deep_in_vendor_annotations_is_handled() {
    let depth = 150_000;
    let text = with_annotations(&format!("{}{}", "<a>".repeat(depth), "</a>".repeat(depth)));
    let md = ModelDescription::parse(&text, "deep.xml").unwrap();
    assert_eq!(md.model_name, "ThermalPlant");
}

#[test]
fn a_hundred_thousand_variables_parse_in_linear_time() {
    let mut variables = String::new();
    for i in 0..100_000 {
        variables.push_str(&format!(
            "    <ScalarVariable name=\"x{i}\" valueReference=\"{}\" causality=\"local\" variability=\"continuous\" description=\"state {i}\">\n      <Real start=\"{i}.5\" unit=\"V\"/>\n    </ScalarVariable>\n",
            i + 1000
        ));
    }
    let text = BASE.replace(
        "<ModelVariables>",
        &format!("<ModelVariables>\n{variables}"),
    );
    let start = Instant::now();
    let md = ModelDescription::parse(&text, "big.xml").unwrap();
    let took = start.elapsed();
    eprintln!(
        "100,000 variables ({} bytes): parsed in {:.3} s",
        text.len(),
        took.as_secs_f64()
    );
    assert!(took < STALL, "{took:?}");
    let x = md.variable("x99999").unwrap();
    let first_line = BASE
        .lines()
        .position(|l| l.contains("<ModelVariables>"))
        .unwrap()
        + 2;
    assert_eq!(x.line, first_line + 3 * 99_999);
}
