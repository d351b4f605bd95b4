//! Every relative link in README.md and docs/*.md must resolve to a file in the repository,
//! and no link may leave it: a clone has nothing outside its own tree.

use std::fs;
use std::path::{Component, Path, PathBuf};

fn repo() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// The Markdown pages checked: the README and every page under docs/ and benches/.
fn pages() -> Vec<PathBuf> {
    let mut pages = vec![repo().join("README.md"), repo().join("benches/README.md")];
    for dir in ["docs"] {
        for entry in fs::read_dir(repo().join(dir)).expect("docs/ exists") {
            let path = entry.expect("readable").path();
            if path.extension().is_some_and(|e| e == "md") {
                pages.push(path);
            }
        }
    }
    pages
}

/// The targets of inline links and images, `[text](target)` and `![alt](target)`, outside
/// code spans and fenced blocks.
fn link_targets(markdown: &str) -> Vec<String> {
    let mut targets = Vec::new();
    let mut in_fence = false;
    for line in markdown.lines() {
        if line.trim_start().starts_with("```") {
            in_fence = !in_fence;
            continue;
        }
        if in_fence {
            continue;
        }
        // Drop code spans: a link inside backticks is text, not a link.
        let text: String = line.split('`').step_by(2).collect::<Vec<_>>().join(" ");
        let mut rest = text.as_str();
        while let Some(at) = rest.find("](") {
            let after = &rest[at + 2..];
            let Some(end) = after.find(')') else { break };
            targets.push(after[..end].trim().to_string());
            rest = &after[end..];
        }
    }
    targets
}

/// `path` normalised without touching the file system (`a/b/../c` → `a/c`).
fn normalise(path: &Path) -> PathBuf {
    let mut out = PathBuf::new();
    for part in path.components() {
        match part {
            Component::ParentDir => {
                out.pop();
            }
            Component::CurDir => {}
            other => out.push(other),
        }
    }
    out
}

#[test]
fn every_relative_link_in_the_docs_resolves_inside_the_repository() {
    let root = normalise(&repo());
    let mut broken = Vec::new();
    let mut checked = 0;
    for page in pages() {
        let text = fs::read_to_string(&page).expect("page readable");
        for target in link_targets(&text) {
            if target.starts_with("http://") || target.starts_with("https://") {
                continue;
            }
            let file = target.split('#').next().unwrap_or_default();
            if file.is_empty() {
                continue; // an anchor on the same page
            }
            checked += 1;
            let resolved = normalise(&page.parent().expect("in a folder").join(file));
            if !resolved.starts_with(&root) {
                broken.push(format!(
                    "{}: {target} leaves the repository",
                    page.display()
                ));
            } else if !resolved.exists() {
                broken.push(format!("{}: {target} does not exist", page.display()));
            }
        }
    }
    assert!(
        checked > 20,
        "only {checked} links found: is the parser still right?"
    );
    assert!(broken.is_empty(), "broken links:\n{}", broken.join("\n"));
}

#[test]
fn the_link_parser_finds_links_and_skips_code() {
    let md = "see [a](x.md) and ![p](docs/p.png)\n`[not](a link)`\n```\n[no](link)\n```\n";
    assert_eq!(link_targets(md), vec!["x.md", "docs/p.png"]);
}

#[test]
fn no_page_points_at_the_steering_folder() {
    for page in pages() {
        let text = fs::read_to_string(&page).expect("page readable");
        assert!(
            !text.contains("../shared"),
            "{} mentions ../shared, a folder outside the repository",
            page.display()
        );
    }
}
