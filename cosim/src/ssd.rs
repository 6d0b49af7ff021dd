//! Reading SSP 1.0 system descriptions: `SystemStructure.ssd` files and `.ssp` archives (a
//! zip holding `SystemStructure.ssd` and, usually, `resources/*.fmu`), with parameter values
//! inline (`ssd:ParameterBinding` > `ssd:ParameterValues` > `ssv:ParameterSet`) or in `.ssv`
//! files (`ssd:ParameterBinding source="..."`). Only the structure is read here; checking it
//! against the FMUs is `system_structure`'s job.
//!
//! Connections may carry an `ssc:LinearTransformation` (factor, offset), applied to the Real
//! value on the way; other transformations are refused.
//!
//! Conventions of this master, beyond SSP 1.0's letter:
//! - a parameter binding on a component names that component's FMU variables (after
//!   removing the binding's `prefix`); a binding on the system names `component.variable`;
//! - a component's `source` is a path relative to the `.ssd` file's directory (or a
//!   `file:` URI); the master's `fmu_dir` option, when given, is searched first by the FMU's
//!   file name, so a system file can run against FMUs built elsewhere;
//! - in an `.ssp`, every reference (a component's `source`, a parameter binding's `source`)
//!   must name a file inside the archive: a relative path without `..` that passes through
//!   no symbolic link. Extraction refuses such entry names; resolution refuses them too, so
//!   an archive cannot load an FMU or read a file from elsewhere on the machine.

use std::io::Write;
use std::path::{Path, PathBuf};

use fmi2_import::VariableType;

use crate::problem::SystemError;
use crate::xml::{self, Element};

#[derive(Debug, Clone)]
pub struct ConnectorDescription {
    pub name: String,
    /// `input`, `output`, `parameter`, `calculatedParameter`, `inout` (SSP kinds).
    pub kind: String,
    pub ty: Option<VariableType>,
    pub unit: Option<String>,
    pub line: usize,
}

#[derive(Debug, Clone)]
pub struct ParameterDescription {
    pub name: String,
    pub ty: VariableType,
    pub value: String,
    /// File and line the value was written in (the .ssd or a .ssv).
    pub file: String,
    pub line: usize,
}

#[derive(Debug, Clone)]
pub struct ComponentDescription {
    pub name: String,
    pub source: String,
    pub connectors: Vec<ConnectorDescription>,
    pub parameters: Vec<ParameterDescription>,
    pub line: usize,
}

#[derive(Debug, Clone)]
pub struct ConnectionDescription {
    /// `None` for a connector of the system itself.
    pub start_element: Option<String>,
    pub start_connector: String,
    pub end_element: Option<String>,
    pub end_connector: String,
    /// `ssc:LinearTransformation`: the value arrives as `factor * value + offset`.
    pub transformation: Option<LinearTransformation>,
    pub line: usize,
}

/// SSP's `ssc:LinearTransformation` of a connection (e.g. a unit conversion).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LinearTransformation {
    pub factor: f64,
    pub offset: f64,
}

impl ConnectionDescription {
    pub fn start_name(&self) -> String {
        endpoint_name(&self.start_element, &self.start_connector)
    }

    pub fn end_name(&self) -> String {
        endpoint_name(&self.end_element, &self.end_connector)
    }
}

fn endpoint_name(element: &Option<String>, connector: &str) -> String {
    match element {
        Some(e) => format!("{e}.{connector}"),
        None => connector.to_string(),
    }
}

/// A parsed system description. Holds the extraction directory of an `.ssp` alive.
#[derive(Debug)]
pub struct SystemDescription {
    /// The file as named in messages.
    pub file: String,
    /// Directory that relative sources are resolved against.
    pub dir: PathBuf,
    pub name: String,
    pub components: Vec<ComponentDescription>,
    /// Connectors of the system itself (top-level inputs and outputs).
    pub connectors: Vec<ConnectorDescription>,
    pub connections: Vec<ConnectionDescription>,
    /// System-level parameter values, named `component.variable`.
    pub parameters: Vec<ParameterDescription>,
    pub start_time: Option<f64>,
    pub stop_time: Option<f64>,
    _extracted: Option<tempfile::TempDir>,
}

impl SystemDescription {
    /// Opens a `.ssd` file, or an `.ssp` archive (extracted with the FMU importer's safe unzip).
    pub fn open(path: &Path) -> Result<SystemDescription, SystemError> {
        let label = path.display().to_string();
        let is_ssp = path
            .extension()
            .is_some_and(|e| e.eq_ignore_ascii_case("ssp"));
        if !is_ssp {
            let dir = path.parent().map(Path::to_path_buf).unwrap_or_default();
            let dir = if dir.as_os_str().is_empty() {
                PathBuf::from(".")
            } else {
                dir
            };
            let text = std::fs::read_to_string(path)
                .map_err(|e| SystemError::one(&label, None, format!("cannot be read ({e})")))?;
            return Self::parse(&text, &label, dir, None);
        }
        let extracted = tempfile::Builder::new()
            .prefix("cosim-ssp-")
            .tempdir()
            .map_err(|e| SystemError::one(&label, None, format!("no temporary directory ({e})")))?;
        fmi2_import::archive::extract(
            path,
            extracted.path(),
            &label,
            fmi2_import::Limits::default(),
        )
        .map_err(|e| {
            SystemError::one(
                &label,
                None,
                e.to_string()
                    .trim_start_matches(&format!("{label}: "))
                    .to_string(),
            )
        })?;
        let ssd = extracted.path().join("SystemStructure.ssd");
        let file = format!("{label}: SystemStructure.ssd");
        let text = std::fs::read_to_string(&ssd).map_err(|e| {
            SystemError::one(
                &label,
                None,
                format!("has no readable SystemStructure.ssd ({e})"),
            )
        })?;
        let dir = extracted.path().to_path_buf();
        Self::parse(&text, &file, dir, Some(extracted))
    }

    /// Parses the text of an `.ssd`; `file` names it in messages and `dir` is where its
    /// relative references point.
    pub fn parse(
        text: &str,
        file: &str,
        dir: PathBuf,
        extracted: Option<tempfile::TempDir>,
    ) -> Result<SystemDescription, SystemError> {
        let root = xml::parse(text)
            .map_err(|(line, message)| SystemError::one(file, Some(line), message))?;
        let fail = |line: usize, message: String| SystemError::one(file, Some(line), message);
        if root.name != "SystemStructureDescription" {
            return Err(fail(
                root.line,
                format!(
                    "the root element is <{}>, not <ssd:SystemStructureDescription>",
                    root.name
                ),
            ));
        }
        let system = root.child("System").ok_or_else(|| {
            fail(
                root.line,
                "<ssd:SystemStructureDescription> has no <ssd:System>".into(),
            )
        })?;
        let name = system
            .attribute("name")
            .or(root.attribute("name"))
            .unwrap_or("system")
            .to_string();

        // References of an extracted archive must stay inside it.
        let archive = extracted.is_some();
        let mut components = Vec::new();
        if let Some(elements) = system.child("Elements") {
            for element in &elements.children {
                match element.name.as_str() {
                    "Component" => components.push(component(element, file, &dir, archive)?),
                    "System" => {
                        return Err(fail(
                            element.line,
                            "nested <ssd:System> elements are not supported by this master".into(),
                        ))
                    }
                    "SignalDictionaryReference" => {
                        return Err(fail(
                            element.line,
                            "signal dictionaries are not supported by this master".into(),
                        ))
                    }
                    _ => {}
                }
            }
        }
        let connectors = match system.child("Connectors") {
            Some(c) => connectors_of(c, file)?,
            None => Vec::new(),
        };
        let mut connections = Vec::new();
        if let Some(list) = system.child("Connections") {
            for c in list.children("Connection") {
                let required = |attribute: &str| {
                    c.attribute(attribute).map(str::to_string).ok_or_else(|| {
                        fail(
                            c.line,
                            format!("<ssd:Connection> lacks the required attribute {attribute}"),
                        )
                    })
                };
                let mut transformation = None;
                if let Some(t) = c.child("LinearTransformation") {
                    let number = |attribute: &str, default: f64| -> Result<f64, SystemError> {
                        match t.attribute(attribute) {
                            None => Ok(default),
                            Some(v) => v.trim().parse().map_err(|_| {
                                fail(t.line, format!("<ssc:LinearTransformation> {attribute}=\"{v}\" is not a number"))
                            }),
                        }
                    };
                    transformation = Some(LinearTransformation {
                        factor: number("factor", 1.0)?,
                        offset: number("offset", 0.0)?,
                    });
                } else if let Some(other) = c
                    .children
                    .iter()
                    .find(|t| t.name.ends_with("Transformation"))
                {
                    return Err(fail(other.line, format!("<ssc:{}> is not supported by this master (only ssc:LinearTransformation)", other.name)));
                }
                connections.push(ConnectionDescription {
                    start_element: c.attribute("startElement").map(str::to_string),
                    start_connector: required("startConnector")?,
                    end_element: c.attribute("endElement").map(str::to_string),
                    end_connector: required("endConnector")?,
                    transformation,
                    line: c.line,
                });
            }
        }
        let parameters = match system.child("ParameterBindings") {
            Some(bindings) => parameter_bindings(bindings, file, &dir, archive)?,
            None => Vec::new(),
        };
        let experiment = root.child("DefaultExperiment");
        let time = |attribute: &str| -> Result<Option<f64>, SystemError> {
            match experiment.and_then(|e| e.attribute(attribute).map(|v| (e, v))) {
                None => Ok(None),
                Some((e, v)) => v.trim().parse().map(Some).map_err(|_| {
                    fail(
                        e.line,
                        format!("<ssd:DefaultExperiment> {attribute}=\"{v}\" is not a number"),
                    )
                }),
            }
        };
        Ok(SystemDescription {
            file: file.to_string(),
            dir,
            name,
            components,
            connectors,
            connections,
            parameters,
            start_time: time("startTime")?,
            stop_time: time("stopTime")?,
            _extracted: extracted,
        })
    }

    /// The system of one FMU and nothing else, as `thermoreg cosim Model.fmu` runs it (the
    /// way fmusim and fmpy run a single FMU): one component called `name`, no connections,
    /// no parameters; its times are the FMU's DefaultExperiment (FMI 2.0 section 2.2.5),
    /// given by the caller, which has read the model description.
    pub fn single_fmu(
        path: &Path,
        name: &str,
        start_time: Option<f64>,
        stop_time: Option<f64>,
    ) -> SystemDescription {
        let file = path.display().to_string();
        SystemDescription {
            dir: path
                .parent()
                .filter(|d| !d.as_os_str().is_empty())
                .map_or_else(|| PathBuf::from("."), Path::to_path_buf),
            name: name.to_string(),
            components: vec![ComponentDescription {
                name: name.to_string(),
                source: path
                    .file_name()
                    .map_or(file.clone(), |n| n.to_string_lossy().into_owned()),
                connectors: Vec::new(),
                parameters: Vec::new(),
                line: 0,
            }],
            connectors: Vec::new(),
            connections: Vec::new(),
            parameters: Vec::new(),
            start_time,
            stop_time,
            file,
            _extracted: None,
        }
    }

    /// Where the FMU of `component` is: `fmu_dir/<file name>` when that exists, otherwise
    /// the source relative to the system file.
    pub fn fmu_path(&self, component: &ComponentDescription, fmu_dir: Option<&Path>) -> PathBuf {
        let source = component
            .source
            .strip_prefix("file://")
            .unwrap_or(&component.source);
        let relative = Path::new(source);
        if let (Some(dir), Some(file_name)) = (fmu_dir, relative.file_name()) {
            let candidate = dir.join(file_name);
            if candidate.exists() {
                return candidate;
            }
        }
        if relative.is_absolute() {
            relative.to_path_buf()
        } else {
            self.dir.join(relative)
        }
    }
}

/// Checks that `reference` (a `source` attribute of an `.ssp`'s SystemStructure.ssd, as
/// `fmu_path` and the `.ssv` reader resolve it) names a file inside the extracted archive
/// `dir`, or says why it does not.
fn inside_archive(dir: &Path, reference: &str) -> Result<(), String> {
    let path = reference.strip_prefix("file://").unwrap_or(reference);
    let relative = fmi2_import::archive::checked_entry_path(path)
        .map_err(|why| format!("is outside the archive (it {why})"))?;
    let mut resolved = dir.to_path_buf();
    for part in relative.components() {
        resolved.push(part);
        if std::fs::symlink_metadata(&resolved).is_ok_and(|m| m.file_type().is_symlink()) {
            let link = resolved.strip_prefix(dir).unwrap_or(&resolved);
            return Err(format!(
                "is outside the archive (it passes through the symbolic link {})",
                link.display()
            ));
        }
    }
    Ok(())
}

fn component(
    element: &Element,
    file: &str,
    dir: &Path,
    archive: bool,
) -> Result<ComponentDescription, SystemError> {
    let fail = |message: String| SystemError::one(file, Some(element.line), message);
    let name = element
        .attribute("name")
        .ok_or_else(|| fail("<ssd:Component> lacks the required attribute name".into()))?
        .to_string();
    let source = element
        .attribute("source")
        .ok_or_else(|| {
            fail(format!(
                "<ssd:Component name=\"{name}\"> lacks the required attribute source"
            ))
        })?
        .to_string();
    if let Some(ty) = element.attribute("type") {
        if ty != "application/x-fmu-sharedlibrary" {
            return Err(fail(format!(
                "<ssd:Component name=\"{name}\"> has type=\"{ty}\"; this master runs FMUs (application/x-fmu-sharedlibrary) only"
            )));
        }
    }
    if archive {
        inside_archive(dir, &source).map_err(|why| {
            fail(format!(
                "component '{name}': source \"{source}\" {why}; an .ssp must hold its FMUs"
            ))
        })?;
    }
    let connectors = match element.child("Connectors") {
        Some(c) => connectors_of(c, file)?,
        None => Vec::new(),
    };
    let parameters = match element.child("ParameterBindings") {
        Some(b) => parameter_bindings(b, file, dir, archive)?,
        None => Vec::new(),
    };
    Ok(ComponentDescription {
        name,
        source,
        connectors,
        parameters,
        line: element.line,
    })
}

fn type_of(name: &str) -> Option<VariableType> {
    Some(match name {
        "Real" => VariableType::Real,
        "Integer" => VariableType::Integer,
        "Boolean" => VariableType::Boolean,
        "String" => VariableType::String,
        "Enumeration" => VariableType::Enumeration,
        _ => return None,
    })
}

fn connectors_of(list: &Element, file: &str) -> Result<Vec<ConnectorDescription>, SystemError> {
    list.children("Connector")
        .map(|c| {
            let name = c.attribute("name").ok_or_else(|| {
                SystemError::one(
                    file,
                    Some(c.line),
                    "<ssd:Connector> lacks the required attribute name",
                )
            })?;
            let kind = c.attribute("kind").ok_or_else(|| {
                SystemError::one(
                    file,
                    Some(c.line),
                    format!("<ssd:Connector name=\"{name}\"> lacks the required attribute kind"),
                )
            })?;
            let type_element = c.children.iter().find(|t| type_of(&t.name).is_some());
            Ok(ConnectorDescription {
                name: name.to_string(),
                kind: kind.to_string(),
                ty: type_element.and_then(|t| type_of(&t.name)),
                unit: type_element
                    .and_then(|t| t.attribute("unit"))
                    .map(str::to_string),
                line: c.line,
            })
        })
        .collect()
}

fn parameter_bindings(
    bindings: &Element,
    file: &str,
    dir: &Path,
    archive: bool,
) -> Result<Vec<ParameterDescription>, SystemError> {
    let mut parameters = Vec::new();
    for binding in bindings.children("ParameterBinding") {
        let prefix = binding.attribute("prefix").unwrap_or("");
        let (set, set_file, owned_root);
        if let Some(source) = binding.attribute("source") {
            if archive {
                inside_archive(dir, source).map_err(|why| {
                    SystemError::one(
                        file,
                        Some(binding.line),
                        format!("parameter file '{source}' {why}"),
                    )
                })?;
            }
            let path = dir.join(source);
            let label = format!("{} (from {file}:{})", path.display(), binding.line);
            let text = std::fs::read_to_string(&path).map_err(|e| {
                SystemError::one(
                    file,
                    Some(binding.line),
                    format!("parameter file '{source}' cannot be read ({e})"),
                )
            })?;
            owned_root =
                xml::parse(&text).map_err(|(line, m)| SystemError::one(&label, Some(line), m))?;
            if owned_root.name != "ParameterSet" {
                return Err(SystemError::one(
                    &label,
                    Some(owned_root.line),
                    format!(
                        "the root element is <{}>, not <ssv:ParameterSet>",
                        owned_root.name
                    ),
                ));
            }
            set = &owned_root;
            set_file = label;
        } else {
            let values = binding.child("ParameterValues").ok_or_else(|| {
                SystemError::one(
                    file,
                    Some(binding.line),
                    "<ssd:ParameterBinding> has neither a source nor <ssd:ParameterValues>",
                )
            })?;
            set = values.child("ParameterSet").ok_or_else(|| {
                SystemError::one(
                    file,
                    Some(values.line),
                    "<ssd:ParameterValues> holds no <ssv:ParameterSet>",
                )
            })?;
            set_file = file.to_string();
        }
        let Some(list) = set.child("Parameters") else {
            continue;
        };
        for p in list.children("Parameter") {
            let fail = |m: String| SystemError::one(&set_file, Some(p.line), m);
            let full = p
                .attribute("name")
                .ok_or_else(|| fail("<ssv:Parameter> lacks the required attribute name".into()))?;
            let name = full.strip_prefix(prefix).unwrap_or(full).to_string();
            let typed = p
                .children
                .iter()
                .find_map(|t| type_of(&t.name).map(|ty| (ty, t)))
                .ok_or_else(|| fail(format!("parameter \"{full}\" has no value element (ssv:Real, ssv:Integer, ssv:Boolean, ssv:String)")))?;
            let value = typed.1.attribute("value").ok_or_else(|| {
                fail(format!(
                    "parameter \"{full}\": <ssv:{}> lacks the attribute value",
                    typed.0.name()
                ))
            })?;
            parameters.push(ParameterDescription {
                name,
                ty: typed.0,
                value: value.to_string(),
                file: set_file.clone(),
                line: p.line,
            });
        }
    }
    Ok(parameters)
}

/// Packs a system into an `.ssp` archive that other SSP tools can run: the `.ssd` becomes
/// `SystemStructure.ssd` with every component's `source` rewritten to `resources/<file>.fmu`,
/// and the FMUs (found as the master finds them, `fmu_dir` first) and referenced `.ssv`
/// files are stored next to it.
pub fn pack_ssp(ssd: &Path, fmu_dir: Option<&Path>, out: &Path) -> Result<(), SystemError> {
    let label = ssd.display().to_string();
    let text = std::fs::read_to_string(ssd)
        .map_err(|e| SystemError::one(&label, None, format!("cannot be read ({e})")))?;
    let description = SystemDescription::open(ssd)?;
    let mut rewritten = text.clone();
    let mut files: Vec<(String, PathBuf)> = Vec::new();
    for c in &description.components {
        let path = description.fmu_path(c, fmu_dir);
        let file_name = path
            .file_name()
            .map(|n| n.to_string_lossy().into_owned())
            .unwrap_or_default();
        if !path.is_file() {
            return Err(SystemError::one(
                &label,
                Some(c.line),
                format!(
                    "component '{}': FMU {} does not exist",
                    c.name,
                    path.display()
                ),
            ));
        }
        let entry = format!("resources/{file_name}");
        rewritten = rewritten.replace(
            &format!("source=\"{}\"", c.source),
            &format!("source=\"{entry}\""),
        );
        if !files.iter().any(|(e, _)| *e == entry) {
            files.push((entry, path));
        }
    }
    // Parameter files keep their relative names; one that points outside cannot be packed.
    let root = xml::parse(&text).map_err(|(line, m)| SystemError::one(&label, Some(line), m))?;
    let mut stack = vec![&root];
    while let Some(e) = stack.pop() {
        if e.name == "ParameterBinding" {
            if let Some(source) = e.attribute("source") {
                let entry = fmi2_import::archive::checked_entry_path(source).map_err(|why| {
                    SystemError::one(
                        &label,
                        Some(e.line),
                        format!("parameter file '{source}' {why}, so it cannot be packed"),
                    )
                })?;
                files.push((
                    entry.to_string_lossy().into_owned(),
                    description.dir.join(source),
                ));
            }
        }
        stack.extend(e.children.iter());
    }
    let write = || -> Result<(), Box<dyn std::error::Error>> {
        let mut zip = zip::ZipWriter::new(std::fs::File::create(out)?);
        let options = zip::write::SimpleFileOptions::default()
            .compression_method(zip::CompressionMethod::Deflated);
        zip.start_file("SystemStructure.ssd", options)?;
        zip.write_all(rewritten.as_bytes())?;
        for (entry, path) in &files {
            zip.start_file(entry.as_str(), options)?;
            zip.write_all(&std::fs::read(path)?)?;
        }
        zip.finish()?;
        Ok(())
    };
    write().map_err(|e| {
        SystemError::one(
            &out.display().to_string(),
            None,
            format!("cannot be written ({e})"),
        )
    })
}
