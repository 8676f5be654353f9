//! The shipped scenario files as a user sees them: the scenarios to run at the top of
//! the folder, the research files in one subfolder per purpose.

use std::path::{Path, PathBuf};

/// The subfolders `amr list` knows, in the order it shows them, with what each holds.
/// A folder not named here is still listed (after these), under its own name.
pub const FOLDERS: &[(&str, &str)] = &[
    (
        "",
        "Scenarios to run: train (or load), evaluate and record PG and AMR-PG",
    ),
    (
        "paper",
        "Evaluations of the shipped paper-config policies behind the CSVs in results/",
    ),
    (
        "authors",
        "The authors' code where it differs from the paper",
    ),
    (
        "experiments",
        "Experiments beyond the paper (proximal penalty, time-varying memory)",
    ),
    (
        "sweeps",
        "Sweeps (amr sweep FILE): cells x methods x seeds, one CSV and one recording",
    ),
];

/// One folder of scenario files.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Group {
    /// The subfolder, "" for the top level.
    pub folder: String,
    /// What its files are for.
    pub title: String,
    /// Its `.toml` files, sorted.
    pub files: Vec<PathBuf>,
}

/// The `.toml` files of `dir` and of its direct subfolders, grouped by folder (top
/// level first, then [`FOLDERS`]' order, then any other folder by name).
pub fn catalogue(dir: &Path) -> std::io::Result<Vec<Group>> {
    let mut groups = vec![group(dir, "")?];
    let mut others = Vec::new();
    for entry in std::fs::read_dir(dir)? {
        let path = entry?.path();
        if !path.is_dir() {
            continue;
        }
        let Some(name) = path.file_name().and_then(|n| n.to_str()) else {
            continue;
        };
        others.push(name.to_owned());
    }
    others.sort_by_key(|n| {
        let known = FOLDERS.iter().position(|(f, _)| f == n);
        (known.unwrap_or(usize::MAX), n.clone())
    });
    for name in others {
        let g = group(dir, &name)?;
        if !g.files.is_empty() {
            groups.push(g);
        }
    }
    Ok(groups)
}

/// Every `.toml` file of the catalogue, as one sorted list of paths under `dir`.
pub fn all_files(dir: &Path) -> std::io::Result<Vec<PathBuf>> {
    let mut files: Vec<PathBuf> = catalogue(dir)?.into_iter().flat_map(|g| g.files).collect();
    files.sort();
    Ok(files)
}

fn group(dir: &Path, folder: &str) -> std::io::Result<Group> {
    let at = if folder.is_empty() {
        dir.to_owned()
    } else {
        dir.join(folder)
    };
    let mut files: Vec<PathBuf> = std::fs::read_dir(&at)?
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.is_file() && p.extension().and_then(|e| e.to_str()) == Some("toml"))
        .collect();
    files.sort();
    let title = FOLDERS
        .iter()
        .find(|(f, _)| *f == folder)
        .map_or_else(|| folder.to_owned(), |(_, t)| (*t).to_owned());
    Ok(Group {
        folder: folder.to_owned(),
        title,
        files,
    })
}
