//! The README's screens are what the program prints: every code block followed by a caption
//! ``*`rubscope …`: …*`` is compared, line by line, with the output of that command.

mod common;

/// (command, block) for every captioned screen of the README.
fn captioned_screens(readme: &str) -> Vec<(String, String)> {
    let lines: Vec<&str> = readme.lines().collect();
    let mut screens = Vec::new();
    let mut open: Option<usize> = None;
    for (i, line) in lines.iter().enumerate() {
        if line.starts_with("```") {
            match open.take() {
                None => open = Some(i),
                Some(start) => {
                    let caption = lines.get(i + 1).copied().unwrap_or("");
                    if let Some(rest) = caption.strip_prefix("*`rubscope ")
                        && let Some((args, _)) = rest.split_once('`')
                    {
                        screens.push((args.to_string(), lines[start + 1..i].join("\n")));
                    }
                }
            }
        }
    }
    screens
}

#[test]
fn the_readme_screens_are_what_rubscope_prints() {
    let readme = std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/README.md"))
        .expect("README.md");
    let screens = captioned_screens(&readme);
    assert!(
        !screens.is_empty(),
        "no captioned screen found in the README"
    );
    for (args, block) in screens {
        let out = common::binary()
            .args(args.split_whitespace())
            .env_remove("NO_COLOR")
            .output()
            .unwrap();
        assert!(out.status.success(), "rubscope {args}: {out:?}");
        let printed = String::from_utf8(out.stdout).unwrap();
        let printed = printed.trim_end_matches('\n');
        if printed != block {
            let first = printed
                .lines()
                .zip(block.lines())
                .position(|(a, b)| a != b)
                .unwrap_or(printed.lines().count().min(block.lines().count()));
            panic!(
                "the README's screen of `rubscope {args}` differs from the program's output \
                 from line {} on (regenerate it with that command):\n{printed}",
                first + 1
            );
        }
    }
}

#[test]
fn captions_name_the_command_of_the_block_above() {
    let text =
        "x\n```\nA\nB\n```\n*`rubscope render phase --width 9`: a caption*\n```sh\nls\n```\n";
    assert_eq!(
        captioned_screens(text),
        vec![("render phase --width 9".to_string(), "A\nB".to_string())]
    );
}
