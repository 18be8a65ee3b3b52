//! Plain-text maps: a custom layout as a character grid (format documented in the README).
//!
//! ```text
//! # comment lines start with '#' followed by a space, or are blank
//! max_steps = 200                  # optional settings before the grid
//! see_through_walls = false
//! legend 1 = door red locked       # optional extra characters: object [colour] [state]
//! #######
//! #>..1.#
//! #..K#G#
//! #######
//! ```
//!
//! A file is a header, then the grid; each line is told apart by its shape alone:
//!
//! * **Grid rows contain no whitespace** (no grid character is a space or tab), and every line
//!   that contains whitespace is a header line. A line is trimmed at its end only.
//! * **The header** comes before the grid: blank lines, comments (first non-blank character
//!   `#`, e.g. `# a note`; a lone `#` or `#note` has no space and is a grid row), settings
//!   `key = value` (`max_steps`, `see_through_walls`; `max_steps=200` has no space and is a
//!   grid row, so an error) and `legend C = object [colour] [state]` lines, each optionally
//!   ending in `# comment`. A header line that is none of these is an error.
//! * **The grid** starts at the first line without whitespace and runs to the end of the file:
//!   every line from there on is a grid row, so a row such as `# ..#` or `>.=.` is never taken
//!   for a comment or a setting (the first has a space, an unknown grid character, and is an
//!   error naming its line and column). Blank lines may only end the file.
//!
//! Built-in characters: `#` wall, `.` empty, `G` goal, `~` lava, `=` floor (blue), `D` closed
//! yellow door, `L` locked yellow door, `O` open yellow door, `K` yellow key, `A` blue ball,
//! `B` yellow box, and exactly one agent `>` `v` `<` `^` (facing right, down, left, up; it
//! stands on an empty cell). Rows must all have the same length.

use std::collections::HashMap;
use std::path::Path;

use crate::cell::{Cell, Color, DoorState, Object};
use crate::env::State;
use crate::error::{Error, Result};
use crate::grid::{Dir, Grid, Pos};

fn builtin(ch: char) -> Option<Cell> {
    Some(match ch {
        '#' => Cell::WALL,
        '.' => Cell::EMPTY,
        'G' => Cell::GOAL,
        '~' => Cell::LAVA,
        '=' => Cell::new(Object::Floor, Color::Blue),
        'D' => Cell::door(Color::Yellow, DoorState::Closed),
        'L' => Cell::door(Color::Yellow, DoorState::Locked),
        'O' => Cell::door(Color::Yellow, DoorState::Open),
        'K' => Cell::new(Object::Key, Color::Yellow),
        'A' => Cell::new(Object::Ball, Color::Blue),
        'B' => Cell::new(Object::Box, Color::Yellow),
        _ => return None,
    })
}

fn agent_dir(ch: char) -> Option<Dir> {
    Some(match ch {
        '>' => Dir::Right,
        'v' => Dir::Down,
        '<' => Dir::Left,
        '^' => Dir::Up,
        _ => return None,
    })
}

fn parse_legend(value: &str) -> std::result::Result<Cell, String> {
    let words: Vec<&str> = value.split_whitespace().collect();
    let obj = words.first().ok_or("legend entry needs an object name")?;
    let object = Object::ALL
        .iter()
        .copied()
        .find(|o| o.name() == *obj && !matches!(o, Object::Unseen | Object::Agent))
        .ok_or_else(|| format!("unknown object {obj:?}"))?;
    let color = match words.get(1) {
        Some(c) => Color::ALL
            .iter()
            .copied()
            .find(|k| k.name() == *c)
            .ok_or_else(|| format!("unknown colour {c:?}"))?,
        None => match object {
            Object::Wall => Color::Grey,
            Object::Goal => Color::Green,
            Object::Floor | Object::Ball => Color::Blue,
            Object::Empty | Object::Lava => Color::Red,
            _ => Color::Yellow,
        },
    };
    let state = match words.get(2) {
        Some(s) => DoorState::ALL
            .iter()
            .copied()
            .find(|k| k.name() == *s)
            .ok_or_else(|| format!("unknown state {s:?}"))?,
        None if object == Object::Door => DoorState::Closed,
        None => DoorState::Open,
    };
    if object != Object::Door && state != DoorState::Open {
        return Err(format!("only doors have a state, not {}", object.name()));
    }
    if words.len() > 3 {
        return Err("legend entry is: object [colour] [state]".into());
    }
    Ok(Cell {
        object,
        color,
        state,
    })
}

/// Parses a text map; `path` names the file in errors, which also give the line.
///
/// The format is in the [module docs](self): a header (comments, settings, legend) and then
/// the grid, told apart by shape (grid rows have no whitespace).
pub fn parse(text: &str, path: &Path) -> Result<State> {
    let err = |line: usize, msg: String| Error::Parse {
        path: path.to_path_buf(),
        line: Some(line),
        msg,
    };
    let mut legend: HashMap<char, Cell> = HashMap::new();
    let mut max_steps: u32 = 0;
    let mut see_through = false;
    let mut rows: Vec<(usize, Vec<char>)> = Vec::new();
    let mut trailing_blank: Option<usize> = None;
    for (k, raw) in text.lines().enumerate() {
        let n = k + 1;
        let line = raw.trim_end();
        if !rows.is_empty() {
            // Inside the grid every line is a row; blank lines may only end the file.
            if line.is_empty() {
                trailing_blank.get_or_insert(n);
                continue;
            }
            if let Some(b) = trailing_blank {
                return Err(err(b, "blank line inside the grid".into()));
            }
            if let Some(col) = line.chars().position(char::is_whitespace) {
                return Err(err(
                    n,
                    format!(
                        "grid row has whitespace at column {} (comments and settings go before \
                         the grid; grid rows have no spaces)",
                        col + 1
                    ),
                ));
            }
            rows.push((n, line.chars().collect()));
            continue;
        }
        if !line.contains(char::is_whitespace) {
            if !line.is_empty() {
                rows.push((n, line.chars().collect()));
            }
            continue;
        }
        // A header line: it has whitespace, so it cannot be a grid row.
        let line = line.trim_start();
        if line.starts_with('#') {
            continue;
        }
        if let Some(rest) = line.strip_prefix("legend ") {
            let (key, value) = rest.split_once('=').ok_or_else(|| {
                err(
                    n,
                    "legend needs `legend C = object [colour] [state]`".into(),
                )
            })?;
            let key = key.trim();
            let mut chars = key.chars();
            let ch = match (chars.next(), chars.next()) {
                (Some(c), None) => c,
                _ => return Err(err(n, format!("legend key {key:?} must be one character"))),
            };
            if builtin(ch).is_some() || agent_dir(ch).is_some() {
                return Err(err(n, format!("legend key {ch:?} is a built-in character")));
            }
            let cell =
                parse_legend(value.split('#').next().unwrap_or("")).map_err(|m| err(n, m))?;
            legend.insert(ch, cell);
            continue;
        }
        let Some((key, value)) = line.split_once('=') else {
            return Err(err(
                n,
                format!(
                    "{line:?} is not a grid row (grid rows have no spaces), a comment \
                     (`# ...`), a setting (`key = value`) or a legend line"
                ),
            ));
        };
        let value = value.split('#').next().unwrap_or("").trim();
        match key.trim() {
            "max_steps" => {
                max_steps = value.parse().ok().filter(|&v| v > 0).ok_or_else(|| {
                    err(
                        n,
                        format!("max_steps must be a positive integer, got {value:?}"),
                    )
                })?
            }
            "see_through_walls" => {
                see_through = value.parse().map_err(|_| {
                    err(
                        n,
                        format!("see_through_walls must be true or false, got {value:?}"),
                    )
                })?
            }
            other => {
                return Err(err(
                    n,
                    format!("unknown setting {other:?} (known: max_steps, see_through_walls)"),
                ));
            }
        }
    }
    let Some((first_line, first)) = rows.first() else {
        return Err(Error::Parse {
            path: path.to_path_buf(),
            line: None,
            msg: "no grid rows".into(),
        });
    };
    let width = first.len();
    let height = rows.len();
    let mut grid = Grid::new(width, height).map_err(|e| err(*first_line, e.to_string()))?;
    let mut agent: Option<(Pos, Dir, usize)> = None;
    for (y, (n, row)) in rows.iter().enumerate() {
        if row.len() != width {
            return Err(err(
                *n,
                format!("row has {} cells, the first row has {width}", row.len()),
            ));
        }
        for (x, &ch) in row.iter().enumerate() {
            let p = Pos::new(x as i32, y as i32);
            if let Some(d) = agent_dir(ch) {
                if let Some((_, _, l)) = agent {
                    return Err(err(
                        *n,
                        format!(
                            "second agent at column {} (the first is on line {l})",
                            x + 1
                        ),
                    ));
                }
                agent = Some((p, d, *n));
                continue;
            }
            let cell = builtin(ch)
                .or_else(|| legend.get(&ch).copied())
                .ok_or_else(|| {
                    let mut msg = format!("unknown character {ch:?} at column {}", x + 1);
                    let text: String = row.iter().collect();
                    if ["max_steps=", "see_through_walls="]
                        .iter()
                        .any(|k| text.starts_with(k))
                    {
                        msg.push_str(
                            " (a line without spaces is a grid row: write settings as \
                             `key = value`, before the grid)",
                        );
                    }
                    err(*n, msg)
                })?;
            grid.set(p, cell);
        }
    }
    let (pos, dir, _) = agent.ok_or_else(|| Error::Parse {
        path: path.to_path_buf(),
        line: None,
        msg: "no agent (one of > v < ^)".into(),
    })?;
    if max_steps == 0 {
        max_steps = 4 * (width * height) as u32;
    }
    Ok(State {
        grid,
        agent_pos: pos,
        agent_dir: dir,
        carrying: None,
        step_count: 0,
        max_steps,
        see_through_walls: see_through,
    })
}

/// Reads a text map file.
pub fn load(path: &Path) -> Result<State> {
    let text = std::fs::read_to_string(path).map_err(|source| Error::Io {
        path: path.to_path_buf(),
        source,
    })?;
    parse(&text, path)
}

/// Writes a state as a text map (legend entries for cells without a built-in character).
pub fn to_text(state: &State) -> String {
    let g = &state.grid;
    let mut legend: Vec<(char, Cell)> = Vec::new();
    let mut rows = String::new();
    let spare = "123456789abcdefghijkmnopqrstuwxyzCEHIJMNPQRSTUWXYZ";
    for y in 0..g.height() as i32 {
        for x in 0..g.width() as i32 {
            let p = Pos::new(x, y);
            if p == state.agent_pos {
                rows.push(['>', 'v', '<', '^'][state.agent_dir as usize]);
                continue;
            }
            let c = g.get(p);
            let ch = "#.G~=DLOKAB"
                .chars()
                .find(|&ch| builtin(ch) == Some(c))
                .unwrap_or_else(|| {
                    if let Some((ch, _)) = legend.iter().find(|(_, l)| *l == c) {
                        *ch
                    } else {
                        let ch = spare.chars().nth(legend.len()).unwrap_or('?');
                        legend.push((ch, c));
                        ch
                    }
                });
            rows.push(ch);
        }
        rows.push('\n');
    }
    let mut out = format!(
        "max_steps = {}\nsee_through_walls = {}\n",
        state.max_steps, state.see_through_walls
    );
    for (ch, c) in legend {
        out.push_str(&format!(
            "legend {ch} = {} {} {}\n",
            c.object.name(),
            c.color.name(),
            c.state.name()
        ));
    }
    out + &rows
}

#[cfg(test)]
mod tests {
    use super::*;

    const MAP: &str = "# a test map\nmax_steps = 50\nlegend 1 = door red locked\n#######\n#>..1.#\n#..K#G#\n#######\n";

    #[test]
    fn parses_cells_agent_and_settings() {
        let s = parse(MAP, Path::new("m.txt")).unwrap();
        assert_eq!((s.grid.width(), s.grid.height(), s.max_steps), (7, 4, 50));
        assert_eq!((s.agent_pos, s.agent_dir), (Pos::new(1, 1), Dir::Right));
        assert_eq!(
            s.grid.get(Pos::new(4, 1)),
            Cell::door(Color::Red, DoorState::Locked)
        );
        assert_eq!(
            s.grid.get(Pos::new(3, 2)),
            Cell::new(Object::Key, Color::Yellow)
        );
        assert_eq!(s.grid.get(Pos::new(5, 2)), Cell::GOAL);
        assert_eq!(s.grid.get(Pos::new(1, 1)), Cell::EMPTY);
    }

    #[test]
    fn to_text_roundtrips_every_layout() {
        for id in [
            "MiniGrid-FourRooms-v0",
            "MiniGrid-DoorKey-8x8-v0",
            "MiniGrid-MultiRoom-N4-S5-v0",
        ] {
            let mut env = crate::Env::new(crate::make(id).unwrap(), 7).unwrap();
            env.reset(11);
            let s = env.state();
            let back = parse(&to_text(&s), Path::new("x")).unwrap();
            assert_eq!(back.grid, s.grid, "{id}");
            assert_eq!(
                (back.agent_pos, back.agent_dir, back.max_steps),
                (s.agent_pos, s.agent_dir, s.max_steps)
            );
        }
    }

    #[test]
    fn bad_maps_name_file_line_and_problem() {
        let cases = [
            ("###\n#>#\n##\n", ":3:", "row has 2 cells"),
            ("###\n#X#\n###\n", ":2:", "unknown character 'X'"),
            ("###\n#.#\n###\n", "m.txt:", "no agent"),
            ("####\n#>>#\n####\n", ":2:", "second agent"),
            ("max_steps = -3\n###\n", ":1:", "max_steps"),
            ("legend # = wall\n#>#\n", ":1:", "built-in"),
            ("legend 1 = dragon\n#>1\n", ":1:", "unknown object"),
            ("speed = 3\n#>#\n", ":1:", "unknown setting"),
            ("", "m.txt", "no grid rows"),
            ("###\n#>#\n\n###\n", ":3:", "blank line inside the grid"),
            ("hello world\n#>#\n", ":1:", "is not a grid row"),
            (
                "max_steps=9\n#>#\n",
                ":1:",
                "write settings as `key = value`",
            ),
        ];
        for (text, loc, what) in cases {
            let e = parse(text, Path::new("m.txt")).unwrap_err().to_string();
            assert!(
                e.starts_with("m.txt") && e.contains(loc) && e.contains(what),
                "{text:?} -> {e}"
            );
        }
    }

    /// Issue 16 #7: a grid row starting with `# ` was dropped as a comment and a first row
    /// holding `=` was read as a setting. Grid rows are now told apart by shape.
    #[test]
    fn grid_rows_are_never_taken_for_comments_or_settings() {
        // `# ..#` is inside the grid: a row with a space, an error on its line and column.
        let e = parse("#####\n# ..#\n#>..#\n#####\n", Path::new("m.txt"))
            .unwrap_err()
            .to_string();
        assert!(e.starts_with("m.txt:2:") && e.contains("column 2"), "{e}");
        // A first row holding `=` (blue floor) is a grid row, not a setting.
        let s = parse(">.=.\n....\n", Path::new("m.txt")).unwrap();
        assert_eq!((s.grid.width(), s.grid.height()), (4, 2));
        assert_eq!((s.agent_pos, s.agent_dir), (Pos::new(0, 0), Dir::Right));
        assert_eq!(
            s.grid.get(Pos::new(2, 0)),
            Cell::new(Object::Floor, Color::Blue)
        );
        // A first row that looks like a comment without its space is a wall row.
        let s = parse("#=#\n#>#\n###\n", Path::new("m.txt")).unwrap();
        assert_eq!(s.grid.height(), 3);
        // Header lines keep working, indented or with trailing comments, and the file may end in
        // blank lines.
        let s = parse(
            "  # note\n#\tx\nmax_steps = 7 # short\nsee_through_walls= true\n\n#>#\n\n\n",
            Path::new("m.txt"),
        )
        .unwrap();
        assert_eq!(
            (s.max_steps, s.see_through_walls, s.grid.height()),
            (7, true, 1)
        );
    }

    /// Parser fuzzing: random texts over the map alphabet and mutations of a good map are
    /// always `Ok` or an error naming the file, never a panic; an `Ok` map round-trips.
    mod fuzz {
        use super::*;
        use proptest::prelude::*;

        const ALPHABET: &[char] = &[
            '#', '.', 'G', '~', '=', 'D', 'L', 'O', 'K', 'A', 'B', '>', 'v', '<', '^', ' ', '\n',
            '\t', '1', 'x', '_', 'm', '\r',
        ];

        fn check(text: &str) {
            match parse(text, Path::new("f.txt")) {
                Ok(s) => {
                    let back = parse(&to_text(&s), Path::new("f.txt")).unwrap();
                    assert_eq!((back.grid, back.agent_pos), (s.grid, s.agent_pos));
                }
                Err(e) => assert!(e.to_string().starts_with("f.txt"), "{e}"),
            }
        }

        proptest! {
            #![proptest_config(ProptestConfig::with_cases(
                fnav_base::fuzz::cases(2000) as u32
            ))]
            #[test]
            fn random_texts_never_panic(chars in prop::collection::vec(0..ALPHABET.len(), 0..80)) {
                check(&chars.iter().map(|&i| ALPHABET[i]).collect::<String>());
            }

            #[test]
            fn mutated_maps_never_panic(edits in prop::collection::vec((0usize..200, 0..ALPHABET.len()), 1..6)) {
                let mut text: Vec<char> = MAP.chars().collect();
                for (at, c) in edits {
                    let at = at % (text.len() + 1);
                    if at < text.len() && c % 3 == 0 {
                        text.remove(at);
                    } else {
                        text.insert(at, ALPHABET[c]);
                    }
                }
                check(&text.into_iter().collect::<String>());
            }
        }
    }
}
