//! Output sets as transactions.
//!
//! An analysis writes `<id>.rrd`, `.png`, `.csv`, `.json` (and a controller or model file
//! when asked). [`Outputs::commit`] makes the set all-or-nothing:
//!
//! 1. **stage** every file beside its target (`.acoss-stage-<pid>-<k>-<name>`), fsync; a
//!    failure here removes the staged files and changes nothing;
//! 2. **lock** each target directory (`.acoss.lock`, an exclusive advisory lock held
//!    until the end), so concurrent runs into one directory commit one after the other;
//! 3. **recover**: complete the interrupted commits of dead processes (their journals
//!    name staged files that are all ready) and remove their stale temporaries;
//! 4. **journal** the renames (`.acoss-journal-<pid>-<k>`, fsynced), **rename** every
//!    file with the manifest (`<id>.json`, which records the size and SHA-256 of every
//!    other file of the set) last, fsync the directory, remove the journal.
//!
//! A run killed before step 4 leaves the old set and staged files that the next commit
//! (or `acoss verify`) removes; a run killed during step 4 leaves a journal from which the
//! next commit (or `acoss verify`) completes the new set. [`verify_dir`] checks every
//! manifest against its files.

use sha2::{Digest, Sha256};
use std::fs::File;
use std::io::Write;
use std::path::{Path, PathBuf};

/// Name of the lock file of an output directory.
pub const LOCK_FILE: &str = ".acoss.lock";
const STAGE_PREFIX: &str = ".acoss-stage-";
const JOURNAL_PREFIX: &str = ".acoss-journal-";
/// Key of the manifest in an output JSON.
pub const MANIFEST_KEY: &str = "files";

/// Why an output set could not be written: the path and the operation.
#[derive(Debug, thiserror::Error)]
#[error("{}: cannot {op}: {source}", path.display())]
pub struct CommitError {
    /// The path.
    pub path: PathBuf,
    /// What was being done ("write", "rename into place", "lock the directory", …).
    pub op: &'static str,
    /// The system's reason.
    #[source]
    pub source: std::io::Error,
}

fn cerr<'a>(path: &'a Path, op: &'static str) -> impl FnOnce(std::io::Error) -> CommitError + 'a {
    move |source| CommitError {
        path: path.to_path_buf(),
        op,
        source,
    }
}

fn dir_of(path: &Path) -> PathBuf {
    path.parent()
        .filter(|p| !p.as_os_str().is_empty())
        .unwrap_or(Path::new("."))
        .to_path_buf()
}

fn sync_dir(dir: &Path) {
    // Directory fsync makes the renames durable; not every platform allows opening a
    // directory, and a failure here loses durability only, not consistency.
    if let Ok(d) = File::open(dir) {
        let _ = d.sync_all();
    }
}

/// SHA-256 of `bytes` in lower-case hex.
pub fn sha256_hex(bytes: &[u8]) -> String {
    Sha256::digest(bytes).iter().map(|b| format!("{b:02x}")).collect()
}

/// Writes `bytes` to `path` atomically as a set of one file (see [`Outputs::commit`]).
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<(), CommitError> {
    let mut o = Outputs::new();
    o.add(path.to_path_buf(), bytes.to_vec());
    o.commit().map(|_| ())
}

/// A set of files produced together, committed as one transaction.
#[derive(Debug, Default)]
pub struct Outputs {
    files: Vec<(PathBuf, Vec<u8>)>,
    manifest: Option<PathBuf>,
}

impl Outputs {
    /// Empty set.
    pub fn new() -> Self {
        Self::default()
    }

    /// Adds a file.
    pub fn add(&mut self, path: PathBuf, bytes: Vec<u8>) {
        self.files.push((path, bytes));
    }

    /// Makes the JSON file at `path` (already added, a JSON object) the set's manifest:
    /// it gets a `files` object with the size and SHA-256 of every other file and is
    /// renamed into place last.
    pub fn set_manifest(&mut self, path: PathBuf) {
        self.manifest = Some(path);
    }

    /// Paths in the set.
    pub fn paths(&self) -> Vec<PathBuf> {
        self.files.iter().map(|(p, _)| p.clone()).collect()
    }

    fn seal_manifest(&mut self) {
        let Some(m) = &self.manifest else { return };
        let Some(mi) = self.files.iter().position(|(p, _)| p == m) else {
            return;
        };
        let mut files = serde_json::Map::new();
        for (i, (p, b)) in self.files.iter().enumerate() {
            if i == mi {
                continue;
            }
            // Files beside the manifest by name; others (a controller written elsewhere)
            // by absolute path, so `acoss verify` finds them from any directory.
            let key = if dir_of(p) == dir_of(m) {
                p.file_name()
                    .map(|n| n.to_string_lossy().to_string())
                    .unwrap_or_default()
            } else {
                abs(p).display().to_string()
            };
            files.insert(key, serde_json::json!({"bytes": b.len(), "sha256": sha256_hex(b)}));
        }
        // Insert `"files": {…}` as the object's last member, as text: re-serialising the
        // document would round its numbers through serde_json's float parser.
        let text = &self.files[mi].1;
        let end = text.iter().rposition(|c| !c.is_ascii_whitespace());
        let Some(end) = end.filter(|e| text[*e] == b'}') else {
            return;
        };
        let Ok(block) = serde_json::to_string_pretty(&serde_json::Value::Object(files)) else {
            return;
        };
        let block = block.replace('\n', "\n  ");
        let body = &text[..end];
        let empty = body
            .iter()
            .rposition(|c| !c.is_ascii_whitespace())
            .is_some_and(|i| body[i] == b'{');
        let mut out = body.to_vec();
        while out.last().is_some_and(|c| c.is_ascii_whitespace()) {
            out.pop();
        }
        out.extend_from_slice(
            format!("{}\n  \"{MANIFEST_KEY}\": {block}\n}}\n", if empty { "" } else { "," }).as_bytes(),
        );
        self.files[mi].1 = out;
        // The manifest last.
        let f = self.files.remove(mi);
        self.files.push(f);
    }

    /// Commits the set (stage, lock, recover, journal, rename; see the module docs);
    /// returns the paths written.
    pub fn commit(mut self) -> Result<Vec<PathBuf>, CommitError> {
        if self.files.is_empty() {
            return Ok(Vec::new());
        }
        self.seal_manifest();
        let pid = std::process::id();
        let nonce = next_nonce();
        // 1. Stage.
        let mut staged: Vec<(PathBuf, PathBuf)> = Vec::with_capacity(self.files.len());
        let stage_all = |staged: &mut Vec<(PathBuf, PathBuf)>| -> Result<(), CommitError> {
            for (k, (p, b)) in self.files.iter().enumerate() {
                let dir = dir_of(p);
                std::fs::create_dir_all(&dir).map_err(cerr(&dir, "create the directory"))?;
                if p.is_dir() {
                    return Err(CommitError {
                        path: p.clone(),
                        op: "write",
                        source: std::io::Error::new(std::io::ErrorKind::IsADirectory, "a directory is in the way"),
                    });
                }
                let name = p
                    .file_name()
                    .map(|n| n.to_string_lossy().to_string())
                    .unwrap_or_else(|| "out".into());
                // tempfile creates the staged file exclusively (never through an existing
                // name or link) and removes it if this run fails before keeping it.
                let (prefix, suffix) = (format!("{STAGE_PREFIX}{pid}-{nonce}-{k}-"), format!("-{name}"));
                let mut builder = tempfile::Builder::new();
                builder.prefix(&prefix).suffix(&suffix).rand_bytes(4);
                #[cfg(unix)]
                builder.permissions(permissions_for(p));
                let mut f = builder.tempfile_in(&dir).map_err(cerr(p, "write"))?;
                f.write_all(b).map_err(cerr(p, "write"))?;
                f.as_file().sync_all().map_err(cerr(p, "write"))?;
                let s = f.into_temp_path().keep().map_err(|e| cerr(p, "write")(e.error))?;
                staged.push((s, p.clone()));
            }
            Ok(())
        };
        if let Err(e) = stage_all(&mut staged) {
            for (s, _) in &staged {
                let _ = std::fs::remove_file(s);
            }
            return Err(e);
        }
        // 2. Lock every target directory, in a fixed order (no deadlock between sets).
        let mut dirs: Vec<PathBuf> = staged.iter().map(|(_, p)| dir_of(p)).collect();
        dirs.sort();
        dirs.dedup();
        let mut locks = Vec::new();
        for d in &dirs {
            match lock_dir(d) {
                Ok(l) => locks.push(l),
                Err(e) => {
                    for (s, _) in &staged {
                        let _ = std::fs::remove_file(s);
                    }
                    return Err(e);
                }
            }
        }
        // 3. Recover what dead processes left.
        for d in &dirs {
            recover_locked(d);
        }
        // 4. Journal, rename (manifest last), forget the journal.
        let jdir = &dirs[0];
        let journal = jdir.join(format!("{JOURNAL_PREFIX}{pid}-{nonce}"));
        let text: String = staged
            .iter()
            .map(|(s, p)| format!("{}\t{}\n", abs(s).display(), abs(p).display()))
            .collect();
        let wrote = (|| {
            let mut f = File::create(&journal)?;
            f.write_all(text.as_bytes())?;
            f.sync_all()
        })();
        if let Err(e) = wrote {
            let _ = std::fs::remove_file(&journal);
            for (s, _) in &staged {
                let _ = std::fs::remove_file(s);
            }
            return Err(cerr(&journal, "write the commit journal")(e));
        }
        sync_dir(jdir);
        let delay = test_rename_delay();
        let mut written = Vec::with_capacity(staged.len());
        for (s, p) in &staged {
            if let Some(d) = delay {
                std::thread::sleep(d);
            }
            if let Err(e) = std::fs::rename(s, p) {
                // Roll forward is impossible for this file: put back nothing, remove the
                // journal and the remaining staged files; the manifest (last) is not
                // renamed, so `acoss verify` reports the set as torn.
                let _ = std::fs::remove_file(&journal);
                for (s2, _) in &staged {
                    let _ = std::fs::remove_file(s2);
                }
                return Err(cerr(p, "rename into place")(e));
            }
            written.push(p.clone());
        }
        for d in &dirs {
            sync_dir(d);
        }
        let _ = std::fs::remove_file(&journal);
        sync_dir(jdir);
        drop(locks);
        Ok(written)
    }
}

/// The permissions of the file being replaced, or rw-r--r-- for a new one (tempfile's
/// own default, rw-------, would hide recordings from the other users of a machine).
#[cfg(unix)]
fn permissions_for(target: &Path) -> std::fs::Permissions {
    use std::os::unix::fs::PermissionsExt;
    match std::fs::metadata(target) {
        Ok(m) => m.permissions(),
        Err(_) => std::fs::Permissions::from_mode(0o644),
    }
}

fn abs(p: &Path) -> PathBuf {
    std::path::absolute(p).unwrap_or_else(|_| p.to_path_buf())
}

fn next_nonce() -> u64 {
    use std::sync::atomic::{AtomicU64, Ordering};
    static N: AtomicU64 = AtomicU64::new(0);
    N.fetch_add(1, Ordering::Relaxed)
}

/// A pause before each rename, for the kill tests only (`ACOSS_TEST_RENAME_DELAY_MS`).
fn test_rename_delay() -> Option<std::time::Duration> {
    std::env::var("ACOSS_TEST_RENAME_DELAY_MS")
        .ok()?
        .parse::<u64>()
        .ok()
        .filter(|ms| *ms > 0 && *ms <= 10_000)
        .map(std::time::Duration::from_millis)
}

fn lock_dir(d: &Path) -> Result<File, CommitError> {
    let p = d.join(LOCK_FILE);
    let f = std::fs::OpenOptions::new()
        .create(true)
        .truncate(false)
        .write(true)
        .open(&p)
        .map_err(cerr(&p, "open the lock file"))?;
    f.lock().map_err(cerr(&p, "lock the directory"))?;
    Ok(f)
}

/// Whether process `pid` is alive (Linux: `/proc/<pid>`; elsewhere assumed alive, so
/// only the age rule below removes its files).
fn alive(pid: u32) -> bool {
    if pid == std::process::id() {
        return true;
    }
    let proc = Path::new("/proc");
    if proc.is_dir() {
        proc.join(pid.to_string()).exists()
    } else {
        true
    }
}

fn pid_of(name: &str, prefix: &str) -> Option<u32> {
    name.strip_prefix(prefix)?.split('-').next()?.parse().ok()
}

/// What [`recover`] did.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct Recovery {
    /// Interrupted commits completed (their journals).
    pub completed: Vec<PathBuf>,
    /// Stale temporaries removed.
    pub removed: Vec<PathBuf>,
}

/// Completes interrupted commits and removes stale temporaries in `dir`, under its lock.
pub fn recover(dir: &Path) -> Result<Recovery, CommitError> {
    if !dir.is_dir() {
        return Ok(Recovery::default());
    }
    let _l = lock_dir(dir)?;
    Ok(recover_locked(dir))
}

fn recover_locked(dir: &Path) -> Recovery {
    let mut r = Recovery::default();
    let Ok(rd) = std::fs::read_dir(dir) else { return r };
    let mut names: Vec<(PathBuf, String)> = rd
        .filter_map(|e| e.ok())
        .map(|e| (e.path(), e.file_name().to_string_lossy().to_string()))
        .collect();
    names.sort();
    // Journals of dead processes: roll forward (every staged file it names was complete
    // and fsynced before the journal was written).
    for (p, n) in &names {
        if let Some(pid) = pid_of(n, JOURNAL_PREFIX)
            && !alive(pid)
        {
            if let Ok(text) = std::fs::read_to_string(p) {
                for line in text.lines() {
                    if let Some((s, t)) = line.split_once('\t')
                        && Path::new(s).exists()
                    {
                        let _ = std::fs::rename(s, t);
                    }
                }
            }
            let _ = std::fs::remove_file(p);
            r.completed.push(p.clone());
        }
    }
    // Staged files of dead processes (killed before their journal) and the temporaries
    // of earlier acoss versions (`.NAME.tmp-PID`).
    for (p, n) in &names {
        let dead_stage = pid_of(n, STAGE_PREFIX).is_some_and(|pid| !alive(pid)) && p.exists();
        let old_tmp = n.starts_with('.')
            && n.rsplit_once(".tmp-")
                .and_then(|(_, pid)| pid.parse::<u32>().ok())
                .is_some_and(|pid| !alive(pid));
        if dead_stage || old_tmp {
            let _ = std::fs::remove_file(p);
            r.removed.push(p.clone());
        }
    }
    if !r.completed.is_empty() || !r.removed.is_empty() {
        sync_dir(dir);
    }
    r
}

/// The state of one output set in a directory.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct SetCheck {
    /// The manifest (`<id>.json`).
    pub manifest: PathBuf,
    /// Files it lists.
    pub files: usize,
    /// Problems: missing files, wrong sizes or checksums.
    pub problems: Vec<String>,
}

/// Checks every manifest (`*.json` with a `files` object) in `dir` against its files.
pub fn verify_dir(dir: &Path) -> std::io::Result<Vec<SetCheck>> {
    let mut out = Vec::new();
    let mut entries: Vec<PathBuf> = std::fs::read_dir(dir)?
        .filter_map(|e| e.ok().map(|e| e.path()))
        .collect();
    entries.sort();
    for p in entries {
        if p.extension().is_none_or(|e| e != "json") {
            continue;
        }
        let Ok(bytes) = std::fs::read(&p) else { continue };
        let Ok(serde_json::Value::Object(obj)) = serde_json::from_slice::<serde_json::Value>(&bytes) else {
            continue;
        };
        let Some(serde_json::Value::Object(files)) = obj.get(MANIFEST_KEY) else {
            continue;
        };
        let mut problems = Vec::new();
        for (name, want) in files {
            let f = if Path::new(name).is_absolute() || name.contains('/') {
                PathBuf::from(name)
            } else {
                dir.join(name)
            };
            match std::fs::read(&f) {
                Err(e) => problems.push(format!("{name}: {e}")),
                Ok(b) => {
                    let sha = sha256_hex(&b);
                    if want["sha256"].as_str() != Some(sha.as_str()) || want["bytes"].as_u64() != Some(b.len() as u64) {
                        problems.push(format!("{name}: {} bytes, sha256 {}… does not match the manifest (changed or replaced since the set was written)", b.len(), &sha[..12]));
                    }
                }
            }
        }
        out.push(SetCheck {
            manifest: p,
            files: files.len(),
            problems,
        });
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_set_commits_whole_with_its_manifest() {
        let d = tempfile::tempdir().unwrap();
        let mut o = Outputs::new();
        o.add(d.path().join("x.csv"), b"a,b\n".to_vec());
        o.add(d.path().join("x.json"), br#"{"id":"x"}"#.to_vec());
        o.add(d.path().join("x.png"), vec![1, 2, 3]);
        o.set_manifest(d.path().join("x.json"));
        let w = o.commit().unwrap();
        assert_eq!(w.last().unwrap(), &d.path().join("x.json"), "manifest renamed last");
        #[cfg(unix)]
        {
            use std::os::unix::fs::PermissionsExt;
            let mode = std::fs::metadata(d.path().join("x.png")).unwrap().permissions().mode() & 0o777;
            assert_eq!(mode, 0o644, "new files are rw-r--r--");
        }
        let v = verify_dir(d.path()).unwrap();
        assert_eq!((v.len(), v[0].files, v[0].problems.len()), (1, 2, 0));
        std::fs::write(d.path().join("x.png"), [9]).unwrap();
        assert_eq!(verify_dir(d.path()).unwrap()[0].problems.len(), 1);
        // No temporaries left.
        let left: Vec<_> = std::fs::read_dir(d.path())
            .unwrap()
            .filter_map(|e| e.ok())
            .map(|e| e.file_name().to_string_lossy().to_string())
            .filter(|n| n.starts_with(".acoss-s") || n.starts_with(".acoss-j"))
            .collect();
        assert!(left.is_empty(), "{left:?}");
    }

    #[test]
    fn a_dead_process_journal_is_completed_and_its_stage_removed() {
        let d = tempfile::tempdir().unwrap();
        // Pid 0 is never a user process: "dead".
        let s = d.path().join(format!("{STAGE_PREFIX}0-0-0-y.csv"));
        std::fs::write(&s, b"new").unwrap();
        let j = d.path().join(format!("{JOURNAL_PREFIX}0-0"));
        std::fs::write(
            &j,
            format!("{}\t{}\n", abs(&s).display(), abs(&d.path().join("y.csv")).display()),
        )
        .unwrap();
        let lone = d.path().join(format!("{STAGE_PREFIX}0-1-0-z.csv"));
        std::fs::write(&lone, b"half").unwrap();
        let r = recover(d.path()).unwrap();
        assert_eq!(r.completed.len(), 1);
        assert_eq!(std::fs::read(d.path().join("y.csv")).unwrap(), b"new");
        assert!(!lone.exists() && !j.exists());
    }

    #[test]
    fn an_unwritable_target_names_the_path_and_changes_nothing() {
        let d = tempfile::tempdir().unwrap();
        std::fs::write(d.path().join("a.csv"), b"old").unwrap();
        std::fs::create_dir(d.path().join("b.png")).unwrap();
        let mut o = Outputs::new();
        o.add(d.path().join("a.csv"), b"new".to_vec());
        o.add(d.path().join("b.png"), b"x".to_vec());
        let e = o.commit().unwrap_err();
        assert!(e.to_string().contains("b.png"), "{e}");
        assert_eq!(std::fs::read(d.path().join("a.csv")).unwrap(), b"old");
    }
}
