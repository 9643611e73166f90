//! Packaging: one `.fmu` archive per model description.

use crate::platforms::{self, Built};
use crate::{docs, xsd};
use fmi_description::{guid_of, packaged_xml, ModelDescription, WorkspaceFmu};
use std::fs::File;
use std::io::Write;
use std::path::{Path, PathBuf};
use zip::write::SimpleFileOptions;

/// What goes into one FMU besides its description and binary.
pub struct FmuContent {
    pub fmu: WorkspaceFmu,
    /// Extra files for `resources/`: (name inside resources, bytes).
    pub resources: Vec<(String, Vec<u8>)>,
}

/// Where things are.
pub struct Layout {
    pub project: PathBuf,
    /// The library built for each platform the FMUs ship.
    pub binaries: Vec<Built>,
    pub out_dir: PathBuf,
}

impl Layout {
    /// Where the shipped binaries' debug info goes: `<out>/debug/<id>.<ext>.debug`.
    pub fn debug_dir(&self) -> PathBuf {
        self.out_dir.join("debug")
    }
}

fn zip_err(e: zip::result::ZipError) -> String {
    format!("writing the archive: {e}")
}

/// Checks, validates and packages one FMU; returns the path of the archive written.
pub fn package(layout: &Layout, content: &FmuContent, schema: &Path) -> Result<PathBuf, String> {
    let id = content.fmu.model_identifier.as_str();
    let src = layout.project.join(content.fmu.description_path());
    let (md, bytes) = ModelDescription::load(&src).map_err(|e| e.to_string())?;
    if md.model_name != id {
        return Err(format!(
            "{}: modelName is '{}', expected '{id}'",
            src.display(),
            md.model_name
        ));
    }
    let guid = guid_of(&bytes);
    let xml = packaged_xml(&bytes).map_err(|e| format!("{}: {e}", src.display()))?;

    let staging = layout.out_dir.join(format!("{id}.modelDescription.xml"));
    std::fs::write(&staging, &xml).map_err(|e| format!("{}: {e}", staging.display()))?;
    xsd::validate(&staging, schema)?;
    std::fs::remove_file(&staging).ok();

    let mut shipped = Vec::new();
    for built in &layout.binaries {
        let bytes = platforms::shipped_bytes(built, &content.fmu, &layout.debug_dir())?;
        let p = built.platform;
        shipped.push((
            p.name,
            format!("binaries/{}/{id}.{}", p.name, p.extension),
            bytes,
        ));
    }
    let fmu_path = layout.out_dir.join(format!("{id}.fmu"));
    // Written next to the target and renamed, so a master loading the FMU meanwhile never
    // reads a half-written archive.
    let part = layout.out_dir.join(format!("{id}.fmu.part"));
    let file = File::create(&part).map_err(|e| format!("{}: {e}", part.display()))?;
    let mut zip = zip::ZipWriter::new(file);
    // Fixed timestamps: the same sources give the same archive.
    let opts = SimpleFileOptions::default()
        .compression_method(zip::CompressionMethod::Deflated)
        .last_modified_time(zip::DateTime::default());
    let add = |zip: &mut zip::ZipWriter<File>, name: &str, data: &[u8]| -> Result<(), String> {
        zip.start_file(name, opts).map_err(zip_err)?;
        zip.write_all(data)
            .map_err(|e| format!("writing {name}: {e}"))
    };
    add(&mut zip, "modelDescription.xml", xml.as_bytes())?;
    zip.add_directory("binaries/", opts).map_err(zip_err)?;
    for (platform, name, bytes) in &shipped {
        zip.add_directory(format!("binaries/{platform}/"), opts)
            .map_err(zip_err)?;
        add(&mut zip, name, bytes)?;
    }
    for dir in ["documentation/", "resources/"] {
        zip.add_directory(dir, opts).map_err(zip_err)?;
    }
    add(
        &mut zip,
        "documentation/index.html",
        docs::index_html(&md, &guid).as_bytes(),
    )?;
    let res_dir = layout.project.join("resources").join(id);
    let mut resources = content.resources.clone();
    if let Ok(entries) = std::fs::read_dir(&res_dir) {
        let mut files: Vec<_> = entries
            .flatten()
            .map(|e| e.path())
            .filter(|p| p.is_file())
            .collect();
        files.sort();
        for p in files {
            let name = p
                .file_name()
                .expect("a file")
                .to_string_lossy()
                .into_owned();
            let data = std::fs::read(&p).map_err(|e| format!("{}: {e}", p.display()))?;
            if !resources.iter().any(|(n, _)| n == &name) {
                resources.push((name, data));
            }
        }
    }
    resources.sort_by(|a, b| a.0.cmp(&b.0));
    for (name, data) in &resources {
        add(&mut zip, &format!("resources/{name}"), data)?;
    }
    zip.finish().map_err(zip_err)?;
    std::fs::rename(&part, &fmu_path).map_err(|e| format!("{}: {e}", fmu_path.display()))?;
    Ok(fmu_path)
}
