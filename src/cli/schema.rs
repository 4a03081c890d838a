//! `ameoba schema`: the JSON Schemas of the file formats, for editors.

use std::io::Write;
use std::path::PathBuf;
use std::process::ExitCode;

use crate::error::{Error, InputError};
use crate::spec::schema::{KINDS, schema_text};

/// `ameoba schema`.
#[derive(Debug, clap::Args)]
pub struct SchemaArgs {
    /// Which format: scene, robot, sweep or design (printed on stdout).
    #[arg(default_value = "scene")]
    pub kind: String,
    /// Write all four, as DIR/{scene,robot,sweep,design}.schema.json, instead.
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,
    /// Print the field reference of all four formats as Markdown tables (type, unit,
    /// range, default, meaning), the tables of docs/SCENES.md.
    #[arg(long, conflicts_with = "out")]
    pub reference: bool,
}

pub(crate) fn cmd_schema(args: &SchemaArgs) -> Result<ExitCode, Error> {
    if args.reference {
        let _ = std::io::stdout()
            .lock()
            .write_all(crate::spec::reference::markdown().as_bytes());
        return Ok(ExitCode::SUCCESS);
    }
    if let Some(dir) = &args.out {
        std::fs::create_dir_all(dir).map_err(|e| InputError::Io {
            path: dir.clone(),
            message: format!("cannot create: {e}"),
        })?;
        for kind in KINDS {
            let path = dir.join(format!("{kind}.schema.json"));
            let text = schema_text(kind).unwrap_or_default();
            crate::output::files::write_atomic(&path, |w| w.write_all(text.as_bytes()))?;
            println!("wrote {}", path.display());
        }
        return Ok(ExitCode::SUCCESS);
    }
    let text = schema_text(&args.kind).ok_or_else(|| InputError::Cli {
        flag: "KIND".into(),
        message: format!("`{}`: allowed {}", args.kind, KINDS.join(", ")),
    })?;
    let _ = std::io::stdout().lock().write_all(text.as_bytes());
    Ok(ExitCode::SUCCESS)
}
