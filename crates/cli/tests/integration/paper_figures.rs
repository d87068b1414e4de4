//! `cargo xtask figures` (`report::paper_figures::render`): the paper's Figs. 7-10 and
//! Table 2 regenerated, each beside its caption, and docs/figures/ up to date.

use crate::{rendered, support};

#[test]
fn the_paper_figures_page_puts_every_figure_beside_its_caption_and_docs_figures_is_current() {
    let root = support::repo();
    let plan = campaign::load_campaign(&root.join("configs/campaigns/table1.toml")).unwrap();
    let paper = campaign::paper::load(&root.join("configs/paper/tables.toml")).unwrap();
    let design = campaign::pipeline::design(&plan).unwrap();
    let v = campaign::validate::validate_campaign_case(&plan, "row02").unwrap();
    let files =
        report::paper_figures::render(&design, &v, &paper, "cargo xtask figures --write").unwrap();
    let page = files
        .iter()
        .find(|f| f.path == std::path::Path::new("README.md"))
        .map(|f| String::from_utf8(f.bytes.clone()).unwrap())
        .unwrap();
    // Every caption of the paper, each followed by a figure or the Table 2 rows.
    for (fig, caption) in report::paper_figures::CAPTIONS {
        assert!(page.contains(&format!("## {fig}")), "{fig} missing");
        assert!(page.contains(caption), "{fig}'s caption missing");
    }
    for check in &v.validation.checks {
        assert!(page.contains(&format!("| {} | {} |", check.subject, check.quantity)));
    }
    assert!(page.contains("| 2.703 % |"), "the paper's Table 2 column");
    // Every image the page links is one of the files, and every SVG renders.
    let dir = tempfile::tempdir().unwrap();
    let mut linked = 0;
    for f in &files {
        let name = f.path.display().to_string();
        if name.ends_with(".svg") {
            assert!(
                page.contains(&format!("]({name})")),
                "{name} not on the page"
            );
            let p = dir.path().join(&f.path);
            std::fs::write(&p, &f.bytes).unwrap();
            rendered::check_svg_figure(&p, 5, 100);
            linked += 1;
        }
    }
    assert_eq!(linked, 6, "Figs. 7 and 8 (two laws each), 9 and 10");
    // docs/figures/ is what `cargo xtask figures --write` writes today.
    for f in &files {
        let committed = std::fs::read(root.join("docs/figures").join(&f.path)).unwrap();
        assert!(
            committed == f.bytes,
            "docs/figures/{} is stale: run `cargo xtask figures --write`",
            f.path.display()
        );
    }
}
