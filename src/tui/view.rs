//! Drawing the terminal lab: a pure function of its state onto a ratatui
//! frame (pictures are rendered on demand and cached, nothing else is
//! changed). The layout: a header line (student, progress), the lesson
//! list beside the step, a note line when there is something to say, and
//! the status line (the controls' values, the log's state).

use super::app::{IdentityScreen, Item, LogState, Phase, Session, TuiApp, parse_number};
use super::keys::HELP;
use super::picture::{BESIDE, ColourMode, HalfBlocks, Slot, arrow_colour, side_for};
use crate::app::{Feedback, Term};
use crate::lesson::{self, Answer, Figure, LABELS, Overlay, ParamKind, Question, Step, params};
use crate::quiz;
use crate::render::mesh::Shading;
use crate::shade::Model;
use ratatui::Frame;
use ratatui::layout::{Constraint, Layout, Rect};
use ratatui::style::{Color, Modifier, Style};
use ratatui::text::{Line, Span};
use ratatui::widgets::{Block, Borders, Clear, Padding, Paragraph};

/// The lesson list's width, in columns (with its border).
const LIST_WIDTH: u16 = 30;

/// Below this width the lesson list is left out: in an 80-column
/// terminal its 30 columns would leave the step too little room.
const LIST_MIN_TOTAL: u16 = 100;

/// The controls' column beside a scene's picture, in columns.
const CONTROLS_WIDTH: u16 = 38;

/// The width of a parameter's gauge, in cells.
const GAUGE: usize = 12;

const GREEN: Color = Color::Green;
const RED: Color = Color::LightRed;
const YELLOW: Color = Color::Yellow;
const DIM: Style = Style::new().add_modifier(Modifier::DIM);
const BOLD: Style = Style::new().add_modifier(Modifier::BOLD);

/// Draws the whole screen.
pub fn draw(app: &mut TuiApp, f: &mut Frame) {
    let area = f.area();
    let colour = app.colour;
    match &mut app.phase {
        Phase::Identity(s) => identity(f, area, s),
        Phase::Lab(s) => session(f, area, s, colour),
    }
    if app.help {
        help(f, area);
    }
}

fn identity(f: &mut Frame, area: Rect, s: &IdentityScreen) {
    let mut lines = vec![
        Line::styled("Shading Lab", BOLD),
        Line::raw(""),
        Line::styled("Who is working?", BOLD),
        Line::raw(""),
        Line::raw("Your student id labels everything you do in this session."),
        Line::raw("On a shared computer, check it is yours before you start."),
        Line::raw(""),
        Line::from(vec![
            Span::raw("Student id: "),
            Span::styled(
                s.typed.clone(),
                Style::new().add_modifier(Modifier::UNDERLINED | Modifier::BOLD),
            ),
            Span::styled("▏", Style::new().add_modifier(Modifier::SLOW_BLINK)),
        ]),
        Line::raw(""),
        Line::styled("Enter starts · Esc quits", DIM),
    ];
    let width = area.width.saturating_sub(4).min(72);
    if let Some(e) = &s.error {
        lines.push(Line::raw(""));
        lines.extend(wrap(
            &[Span::styled(e.clone(), Style::new().fg(RED))],
            width,
        ));
    }
    let h = u16::try_from(lines.len())
        .unwrap_or(u16::MAX)
        .min(area.height);
    let top = area.y + area.height.saturating_sub(h) / 3;
    let left = area.x + area.width.saturating_sub(width) / 2;
    f.render_widget(Paragraph::new(lines), Rect::new(left, top, width, h));
}

fn help(f: &mut Frame, area: Rect) {
    let keys_w = HELP.iter().map(|(k, _)| width_of(k)).max().unwrap_or(0) + 2;
    let w = area.width.saturating_sub(4).min(100);
    let what_w = w.saturating_sub(keys_w as u16 + 4).max(10);
    let mut lines = Vec::new();
    for (k, what) in HELP {
        let pad = keys_w.saturating_sub(width_of(k));
        let wrapped = wrap(&[Span::raw(*what)], what_w);
        for (i, l) in wrapped.into_iter().enumerate() {
            let mut spans = vec![if i == 0 {
                Span::styled(format!("{k}{}", " ".repeat(pad)), BOLD)
            } else {
                Span::raw(" ".repeat(keys_w))
            }];
            spans.extend(l.spans);
            lines.push(Line::from(spans));
        }
    }
    lines.push(Line::raw(""));
    lines.push(Line::styled("Any key closes this list.", DIM));
    let h = (u16::try_from(lines.len()).unwrap_or(u16::MAX) + 2).min(area.height);
    let rect = Rect::new(
        area.x + area.width.saturating_sub(w) / 2,
        area.y + area.height.saturating_sub(h) / 2,
        w,
        h,
    );
    f.render_widget(Clear, rect);
    f.render_widget(
        Paragraph::new(lines).block(
            Block::bordered()
                .title(" Keys ")
                .padding(Padding::horizontal(1)),
        ),
        rect,
    );
}

fn session(f: &mut Frame, area: Rect, s: &mut Session, colour: ColourMode) {
    let note = note_lines(s, area.width);
    let [header, body, note_area, status] = Layout::vertical([
        Constraint::Length(1),
        Constraint::Min(3),
        Constraint::Length(u16::try_from(note.len()).unwrap_or(2)),
        Constraint::Length(1),
    ])
    .areas(area);
    header_line(f, header, s);
    let (list, pane) = if area.width >= LIST_MIN_TOTAL {
        let [l, p] =
            Layout::horizontal([Constraint::Length(LIST_WIDTH), Constraint::Min(10)]).areas(body);
        (Some(l), p)
    } else {
        (None, body)
    };
    if let Some(l) = list {
        lessons(f, l, s);
    }
    step_pane(f, pane, s, colour);
    f.render_widget(Paragraph::new(note), note_area);
    status_line(f, status, s);
}

fn header_line(f: &mut Frame, area: Rect, s: &Session) {
    let (answered, total) = s.lab.questions_answered();
    let bar_w = 20;
    let filled = (answered * bar_w).checked_div(total).unwrap_or(0);
    let line = Line::from(vec![
        Span::styled(" Shading Lab ", BOLD.add_modifier(Modifier::REVERSED)),
        Span::raw("  Student: "),
        Span::styled(s.lab.student().to_string(), BOLD),
        Span::raw("   "),
        Span::styled("█".repeat(filled), Style::new().fg(GREEN)),
        Span::styled("░".repeat(bar_w - filled), DIM),
        Span::raw(format!(" {answered} of {total} questions answered")),
    ]);
    f.render_widget(Paragraph::new(line), area);
}

fn lessons(f: &mut Frame, area: Rect, s: &Session) {
    let current = s.lab.position().0;
    let inner_w = area.width.saturating_sub(2);
    let mut lines = Vec::new();
    let mut current_line = 0;
    for (i, l) in s.lab.course().lessons.iter().enumerate() {
        let mark = if s.lab.lesson_done(i) { "●" } else { "○" };
        let text = format!("{mark} {}. {}", i + 1, l.title);
        let style = if i == current {
            BOLD.add_modifier(Modifier::REVERSED)
        } else {
            Style::new()
        };
        if i == current {
            current_line = lines.len();
        }
        lines.push(Line::styled(truncate(&text, inner_w), style));
    }
    lines.push(Line::raw(""));
    lines.push(Line::styled("[ and ] change lesson", DIM));
    lines.push(Line::styled("R starts it afresh", DIM));
    // Keep the current lesson in view in a short pane.
    let visible = usize::from(area.height.saturating_sub(2));
    let scroll = (current_line + 1).saturating_sub(visible);
    f.render_widget(
        Paragraph::new(lines)
            .scroll((u16::try_from(scroll).unwrap_or(0), 0))
            .block(Block::bordered().title(" Lessons ")),
        area,
    );
}

fn note_lines(s: &Session, width: u16) -> Vec<Line<'static>> {
    let style = Style::new().fg(YELLOW);
    let text = if let Some(id) = &s.confirm_reset {
        format!(
            "Start lesson '{id}' afresh? Your earlier answers stay in the log; grading \
             still counts them. y: yes, reset · n: no"
        )
    } else if let Some(n) = &s.note {
        n.clone()
    } else {
        return Vec::new();
    };
    let mut lines = wrap(&[Span::styled(text, style)], width.saturating_sub(1));
    lines.truncate(2);
    lines
}

fn status_line(f: &mut Frame, area: Rect, s: &Session) {
    let (log_text, log_style) = match &s.log {
        LogState::Saved => ("Log: saved".to_string(), Style::new().fg(GREEN)),
        LogState::Unsaved(m) => (format!("Log: not saved: {m}"), Style::new().fg(RED)),
    };
    let right = vec![
        Span::raw(" "),
        Span::styled(log_text, log_style),
        Span::styled("  ? keys ", DIM),
    ];
    let right_w = right.iter().map(Span::width).sum::<usize>();
    let right_w = u16::try_from(right_w)
        .unwrap_or(u16::MAX)
        .min(area.width / 2);
    let [left_area, right_area] =
        Layout::horizontal([Constraint::Min(0), Constraint::Length(right_w)]).areas(area);
    let (_, step) = s.lab.position();
    let steps = s.lab.current_lesson().steps.len();
    let mut left = vec![Span::styled(format!(" Step {}/{steps} ", step + 1), BOLD)];
    let items = s.items();
    if items.is_empty() {
        let hint = match s.lab.current_step() {
            Step::Question(_) => match s.lab.current_question() {
                Some(q) if q.instance.numeric.is_some() => {
                    "type the number · Enter submits".to_owned()
                }
                Some(q) => format!(
                    "{} pick · Enter submits",
                    quiz::choice_keys(q.instance.choices.len(), false)
                ),
                None => String::new(),
            },
            _ => "→ next · ← previous".to_owned(),
        };
        left.push(Span::styled(hint, DIM));
    } else {
        let used = left.iter().map(Span::width).sum::<usize>();
        let room = usize::from(left_area.width).saturating_sub(used);
        left.extend(status_items(s, &items, room));
    }
    f.render_widget(Paragraph::new(Line::from(left)), left_area);
    f.render_widget(Paragraph::new(Line::from(right)), right_area);
}

/// The controls and their values for the status line, in `room` cells:
/// by their names, else by their short names; if even those do not fit,
/// as many as fit, starting early enough to show the selected one ('…'
/// marks those left out).
fn status_items(s: &Session, items: &[Item], room: usize) -> Vec<Span<'static>> {
    let texts = |short: bool| -> Vec<String> {
        items
            .iter()
            .enumerate()
            .map(|(i, item)| {
                let (name, value) = item_text(s, *item);
                let name = if short {
                    short_name(*item).to_string()
                } else {
                    name
                };
                let mark = if i == s.selected { "▸" } else { "" };
                if value.is_empty() {
                    format!("{mark}{name}")
                } else {
                    format!("{mark}{name} {value}")
                }
            })
            .collect()
    };
    // Each text takes a space before it.
    let total = |t: &[String]| t.iter().map(|x| width_of(x) + 1).sum::<usize>();
    let mut t = texts(false);
    if total(&t) > room {
        t = texts(true);
    }
    let selected = s.selected.min(t.len().saturating_sub(1));
    let mut first = 0;
    while first < selected && total(&t[first..=selected]) + 4 > room {
        first += 1;
    }
    let mut spans = Vec::new();
    let mut used = 0;
    if first > 0 {
        spans.push(Span::styled(" …", DIM));
        used += 2;
    }
    for (i, text) in t.iter().enumerate().skip(first) {
        let w = width_of(text) + 1;
        let reserve = if i + 1 < t.len() { 2 } else { 0 };
        if used + w + reserve > room && i != selected {
            spans.push(Span::styled(" …", DIM));
            break;
        }
        used += w;
        spans.push(Span::raw(" "));
        spans.push(if i == selected {
            Span::styled(text.clone(), BOLD.add_modifier(Modifier::REVERSED))
        } else {
            Span::raw(text.clone())
        });
    }
    spans
}

/// A control's name in a crowded status line.
fn short_name(item: Item) -> &'static str {
    match item {
        Item::Param(kind) => match kind {
            ParamKind::Shininess => "n",
            ParamKind::LightAz => "light az",
            ParamKind::LightEl => "light el",
            ParamKind::ViewAz => "view az",
            ParamKind::ViewEl => "view el",
            ParamKind::SpotAngle => "θ",
            ParamKind::SpotExponent => "spot exp",
            ParamKind::BumpStrength => "bump",
            ParamKind::Day => "day",
            other => other.label().0,
        },
        Item::Term(Term::Ambient) => "amb",
        Item::Term(Term::Diffuse) => "diff",
        Item::Term(Term::Specular) => "spec",
        Item::Model => "model",
        Item::Shading => "shading",
        Item::Exposure => "exp",
    }
}

fn step_pane(f: &mut Frame, area: Rect, s: &mut Session, colour: ColourMode) {
    let position = s.lab.position();
    s.pictures.at(position);
    let (_, step) = position;
    let l = s.lab.current_lesson();
    let kind = s.lab.current_step().kind();
    let title = format!(
        " {} · step {} of {} · {kind} ",
        l.title,
        step + 1,
        l.steps.len()
    );
    let block = Block::bordered().borders(Borders::ALL).title(title);
    let inner = block.inner(area);
    f.render_widget(block, area);
    if inner.width < 4 || inner.height < 2 {
        return;
    }
    let step = s.lab.current_step().clone();
    let mut lines: Vec<Line<'static>> = Vec::new();
    let text_area = match &step {
        Step::Text { title, paragraphs } => {
            heading(&mut lines, title.as_deref(), inner.width);
            for p in paragraphs {
                lines.extend(wrap(&rich(p, Style::new()), inner.width));
                lines.push(Line::raw(""));
            }
            inner
        }
        Step::Scene {
            title,
            caption,
            hidden,
            beside,
            overlays,
            ..
        } => scene_step(
            f,
            inner,
            s,
            colour,
            &SceneText {
                title: title.as_deref(),
                caption,
                hidden,
                beside: *beside,
                overlays,
            },
            &mut lines,
        ),
        Step::Diagram {
            title,
            caption,
            diagram,
            scene,
        } => {
            let figure = Figure::Diagram {
                diagram: diagram.clone(),
                scene: scene.clone(),
            };
            let mut top = Vec::new();
            heading(&mut top, title.as_deref(), inner.width);
            let cap = wrap(&rich(caption, Style::new()), inner.width);
            let cap_h = cap.len().min(usize::from(inner.height / 3));
            let top_h = u16::try_from(top.len()).unwrap_or(0);
            let pic_h = inner
                .height
                .saturating_sub(top_h + u16::try_from(cap_h).unwrap_or(0));
            f.render_widget(Paragraph::new(top), inner);
            let pic = Rect::new(inner.x, inner.y + top_h, inner.width, pic_h);
            let drawn = picture(f, pic, s, None, &figure, false, &[], 1.0, colour);
            lines = cap;
            Rect::new(
                inner.x,
                drawn.bottom(),
                inner.width,
                inner.bottom().saturating_sub(drawn.bottom()),
            )
        }
        Step::Compare {
            title,
            caption,
            panels,
        } => {
            let mut top = Vec::new();
            heading(&mut top, title.as_deref(), inner.width);
            let top_h = u16::try_from(top.len()).unwrap_or(0);
            f.render_widget(Paragraph::new(top), inner);
            let cap = wrap(&rich(caption, Style::new()), inner.width);
            let cap_h = u16::try_from(cap.len().min(3)).unwrap_or(3);
            let grid = Rect::new(
                inner.x,
                inner.y + top_h,
                inner.width,
                inner.height.saturating_sub(top_h + cap_h),
            );
            let figures: Vec<(char, &Figure, &str)> = panels
                .iter()
                .zip(LABELS)
                .map(|(p, l)| (l, &p.figure, p.caption.as_str()))
                .collect();
            let bottom = panel_grid(f, grid, s, &figures, colour);
            lines = cap;
            Rect::new(
                inner.x,
                bottom,
                inner.width,
                inner.bottom().saturating_sub(bottom),
            )
        }
        Step::Code {
            title,
            language,
            source,
            marked,
            caption,
        } => {
            heading(&mut lines, title.as_deref(), inner.width);
            code(&mut lines, language, source, marked, colour);
            if !caption.is_empty() {
                lines.push(Line::raw(""));
                lines.extend(wrap(&rich(caption, Style::new()), inner.width));
            }
            inner
        }
        Step::Question(q) => question(f, inner, s, &q.clone(), colour, &mut lines),
    };
    scrolled(f, text_area, s, lines);
}

/// Draws `lines` in `area` from the session's scroll position (kept within
/// the text, and moved to the end once when feedback just arrived).
fn scrolled(f: &mut Frame, area: Rect, s: &mut Session, lines: Vec<Line<'static>>) {
    if area.height == 0 || area.width == 0 {
        return;
    }
    let max = lines.len().saturating_sub(usize::from(area.height));
    let max = u16::try_from(max).unwrap_or(u16::MAX);
    if std::mem::take(&mut s.scroll_to_end) {
        s.scroll = max;
    }
    s.scroll = s.scroll.min(max);
    f.render_widget(Paragraph::new(lines).scroll((s.scroll, 0)), area);
    // Text that does not fit says so on the pane's bottom border (the row
    // below the text area).
    let mark = match (s.scroll > 0, s.scroll < max) {
        (true, true) => " ↑ more above · ↓ more below ",
        (false, true) => " ↓ more below: ↓ / End ",
        (true, false) => " ↑ more above: ↑ / Home ",
        (false, false) => return,
    };
    let w = u16::try_from(width_of(mark)).unwrap_or(u16::MAX);
    if area.bottom() < f.area().bottom() && w <= area.width {
        let rect = Rect::new(area.right() - w, area.bottom(), w, 1);
        f.render_widget(
            Paragraph::new(Span::styled(mark, Style::new().fg(YELLOW))),
            rect,
        );
    }
}

fn heading(lines: &mut Vec<Line<'static>>, title: Option<&str>, width: u16) {
    if let Some(t) = title {
        lines.extend(wrap(&[Span::styled(t.to_string(), BOLD)], width));
        lines.push(Line::raw(""));
    }
}

/// What a scene step shows besides its scene.
struct SceneText<'a> {
    title: Option<&'a str>,
    caption: &'a str,
    hidden: &'a [ParamKind],
    beside: Option<crate::render::slides::DiagramKind>,
    overlays: &'a [Overlay],
}

/// A scene step: the picture (and the diagram beside it) with the
/// caption and controls beside or below, whichever leaves the picture
/// larger (below, they are wrapped to the pane's width). Returns the area
/// for the text (`lines`: caption and controls).
fn scene_step(
    f: &mut Frame,
    inner: Rect,
    s: &mut Session,
    colour: ColourMode,
    step: &SceneText<'_>,
    lines: &mut Vec<Line<'static>>,
) -> Rect {
    let mut top = Vec::new();
    heading(&mut top, step.title, inner.width);
    let top_h = u16::try_from(top.len()).unwrap_or(0).min(inner.height / 3);
    f.render_widget(Paragraph::new(top), inner);
    let rest = Rect::new(inner.x, inner.y + top_h, inner.width, inner.height - top_h);
    let pictures = if step.beside.is_some() { 2 } else { 1 };
    let each = |w: u16, h: u16| {
        side_for(Rect::new(
            0,
            0,
            w.saturating_sub(pictures - 1) / pictures,
            h,
        ))
    };
    // Beside: a column of at most CONTROLS_WIDTH right of the pictures.
    let controls_w = CONTROLS_WIDTH.min(rest.width / 2);
    let side_beside = each(rest.width.saturating_sub(controls_w + 1), rest.height);
    // Below: the text at the pane's width, under pictures that leave it at
    // least half the height (it scrolls if it needs more).
    let below = controls_lines(s, step, rest.width, colour);
    let below_text_h = u16::try_from(below.len()).unwrap_or(u16::MAX);
    let below_h = rest
        .height
        .saturating_sub(below_text_h.min(rest.height / 2).max(3));
    let side_below = each(rest.width, below_h);
    let Some(scene) = s.lab.shown_scene() else {
        return rest;
    };
    let exposure = s.lab.exposure();
    let figure = Figure::Scene(scene.clone());
    let beside_figure = step.beside.map(|k| lesson::beside_figure(k, &scene));
    let is_beside = side_beside >= side_below;
    let side = if is_beside { side_beside } else { side_below };
    let pic_w = u16::try_from(side).unwrap_or(0);
    let pic_h = pic_w / 2;
    let drawn = picture(
        f,
        Rect::new(rest.x, rest.y, pic_w, pic_h),
        s,
        None,
        &figure,
        false,
        step.overlays,
        exposure,
        colour,
    );
    let mut right = drawn.right();
    if let Some(b) = &beside_figure {
        let d = picture(
            f,
            Rect::new(right + 1, rest.y, pic_w, pic_h),
            s,
            BESIDE,
            b,
            false,
            &[],
            1.0,
            colour,
        );
        right = d.right();
    }
    if is_beside {
        let x = right + 1;
        let w = rest.right().saturating_sub(x);
        *lines = controls_lines(s, step, w, colour);
        Rect::new(x, rest.y, w, rest.height)
    } else {
        *lines = below;
        let y = rest.y + pic_h;
        Rect::new(rest.x, y, rest.width, rest.bottom().saturating_sub(y))
    }
}

/// A scene step's text: its caption, the arrows' colours, the controls
/// with their values and the keys that change them, wrapped to `w`.
fn controls_lines(
    s: &Session,
    step: &SceneText<'_>,
    w: u16,
    colour: ColourMode,
) -> Vec<Line<'static>> {
    let SceneText {
        caption, hidden, ..
    } = step;
    let mut lines = Vec::new();
    if !caption.is_empty() {
        lines.extend(wrap(&rich(caption, Style::new()), w));
        lines.push(Line::raw(""));
    }
    if !step.overlays.is_empty() {
        let mut spans = vec![Span::raw("Arrows:")];
        for (label, name) in [
            ('N', "normal"),
            ('L', "light"),
            ('V', "viewer"),
            ('R', "reflection"),
            ('H', "half vector"),
        ] {
            let style = BOLD.fg(colour.color(arrow_colour(label)));
            spans.push(Span::raw(" "));
            spans.push(Span::styled(format!("━ {label}"), style));
            spans.push(Span::raw(format!(" {name}")));
        }
        lines.extend(wrap(&spans, w));
        lines.push(Line::raw(""));
    }
    let items = s.items();
    let name_w = items
        .iter()
        .map(|i| width_of(&item_text(s, *i).0))
        .max()
        .unwrap_or(0);
    let value_w = items
        .iter()
        .map(|i| width_of(&item_text(s, *i).1))
        .max()
        .unwrap_or(0);
    // A narrow column keeps the values and leaves the gauges out.
    let gauges = usize::from(w) >= 2 + name_w + 1 + GAUGE + 1 + value_w;
    let scene = s.lab.current_scene();
    let ranges = match s.lab.current_step() {
        Step::Scene { params: ps, .. } => ps.clone(),
        _ => Vec::new(),
    };
    for (i, item) in items.iter().enumerate() {
        let (name, value) = item_text(s, *item);
        let selected = i == s.selected;
        let style = if selected {
            BOLD.add_modifier(Modifier::REVERSED)
        } else {
            Style::new()
        };
        let mut spans = vec![
            Span::raw(if selected { "▸ " } else { "  " }),
            Span::styled(
                format!(
                    "{name}{}",
                    " ".repeat(name_w.saturating_sub(width_of(&name)))
                ),
                style,
            ),
            Span::raw(" "),
        ];
        if let Item::Param(kind) = item
            && gauges
            && let (Some(p), Some(v)) = (
                ranges.iter().find(|p| p.param == *kind),
                scene.and_then(|sc| params::get(sc, *kind)),
            )
        {
            spans.push(Span::styled(gauge(v, p.min, p.max), DIM));
            spans.push(Span::raw(" "));
        }
        let hidden_value = matches!(item, Item::Param(k) if hidden.contains(k));
        if !hidden_value {
            spans.push(Span::raw(value));
        }
        lines.push(Line::from(spans));
    }
    lines.push(Line::raw(""));
    let mut help =
        String::from("Tab selects · +/− or h/l change · PgUp/PgDn or H/L by 10 · r resets");
    if s.lab.light_movable() {
        help.push_str(" · Shift+arrows or i j k m move the light");
    }
    lines.extend(wrap(&[Span::styled(help, DIM)], w));
    lines
}

/// A slider's position as text: `━━━━●───────`.
fn gauge(v: f32, min: f32, max: f32) -> String {
    let t = if max > min {
        ((v - min) / (max - min)).clamp(0.0, 1.0)
    } else {
        0.0
    };
    let at = (t * (GAUGE - 1) as f32).round() as usize;
    (0..GAUGE)
        .map(|i| match i.cmp(&at) {
            std::cmp::Ordering::Less => '━',
            std::cmp::Ordering::Equal => '●',
            std::cmp::Ordering::Greater => '─',
        })
        .collect()
}

/// A control's name and its value as shown (hidden parameters' values are
/// left out by the caller).
pub(super) fn item_text(s: &Session, item: Item) -> (String, String) {
    let lab = &s.lab;
    match item {
        Item::Param(kind) => {
            let (name, unit) = kind.label();
            let hidden =
                matches!(lab.current_step(), Step::Scene { hidden, .. } if hidden.contains(&kind));
            let value = if hidden {
                "·".to_string()
            } else {
                let step = match lab.current_step() {
                    Step::Scene { params: ps, .. } => {
                        ps.iter().find(|p| p.param == kind).map_or(0.01, |p| p.step)
                    }
                    _ => 0.01,
                };
                lab.current_scene()
                    .and_then(|sc| params::get(sc, kind))
                    .map_or_else(|| "–".to_string(), |v| format!("{}{unit}", fixed(v, step)))
            };
            (name.to_string(), value)
        }
        Item::Term(t) => (
            t.name().to_string(),
            if lab.terms().get(t) { "on" } else { "off" }.to_string(),
        ),
        Item::Model => (
            "model".into(),
            lab.current_scene()
                .map_or("–", |sc| model_name(sc.model))
                .to_string(),
        ),
        Item::Shading => (
            "shading".into(),
            lab.current_scene()
                .and_then(|sc| sc.object.mesh.as_ref())
                .map_or("–", |m| shading_name(m.shading))
                .to_string(),
        ),
        Item::Exposure => (
            "exposure".into(),
            format!("×{}", trim_float(lab.exposure())),
        ),
    }
}

fn model_name(m: Model) -> &'static str {
    match m {
        Model::Lambert => "Lambert",
        Model::Phong => "Phong",
        Model::BlinnPhong => "Blinn-Phong",
    }
}

fn shading_name(s: Shading) -> &'static str {
    match s {
        Shading::Flat => "flat",
        Shading::Gouraud => "Gouraud",
        Shading::Phong => "Phong",
    }
}

/// `v` with as many decimals as `step` has (0.05 → 2, 1 → 0).
fn fixed(v: f32, step: f32) -> String {
    let s = step.to_string();
    let decimals = s.split_once('.').map_or(0, |(_, d)| d.len()).min(4);
    format!("{v:.decimals$}")
}

/// At most two decimals, trailing zeros dropped: 1, 1.26, 0.5.
fn trim_float(v: f32) -> String {
    let s = format!("{v:.2}");
    s.trim_end_matches('0').trim_end_matches('.').to_string()
}

/// Draws `figure` as the largest square that fits in `area` (top left),
/// rendering it if needed; a message if it cannot be drawn. Returns the
/// rectangle used.
#[allow(clippy::too_many_arguments)]
fn picture(
    f: &mut Frame,
    area: Rect,
    s: &mut Session,
    slot: Slot,
    figure: &Figure,
    untitled: bool,
    overlays: &[Overlay],
    exposure: f32,
    colour: ColourMode,
) -> Rect {
    let area = area.intersection(f.area());
    let side = side_for(area);
    if side < 8 {
        return Rect::new(area.x, area.y, 0, 0);
    }
    match s
        .pictures
        .get(slot, figure, untitled, overlays, side, exposure)
    {
        Ok(shown) => {
            let w = u16::try_from(side).unwrap_or(0);
            let rect = Rect::new(area.x, area.y, w, w / 2);
            f.render_widget(
                HalfBlocks {
                    rgba: &shown.rgba,
                    width: side,
                    height: side,
                    colour,
                },
                rect,
            );
            s.pictures.drawn(slot, rect);
            rect
        }
        Err(e) => {
            let lines = wrap(
                &[Span::styled(
                    format!("This picture could not be drawn: {e}"),
                    Style::new().fg(RED),
                )],
                area.width,
            );
            let h = u16::try_from(lines.len()).unwrap_or(1).min(area.height);
            let rect = Rect::new(area.x, area.y, area.width, h);
            f.render_widget(Paragraph::new(lines), rect);
            rect
        }
    }
}

/// Labelled pictures in the grid (columns × rows) that makes them
/// largest, each with its caption's first lines. Returns the row below.
fn panel_grid(
    f: &mut Frame,
    grid: Rect,
    s: &mut Session,
    figures: &[(char, &Figure, &str)],
    colour: ColourMode,
) -> u16 {
    let n = figures.len().max(1);
    // Per panel: a label line, the picture, two caption lines.
    let extra: u16 = if figures.iter().any(|(_, _, c)| !c.is_empty()) {
        3
    } else {
        1
    };
    let fit = |columns: usize| -> usize {
        let rows = n.div_ceil(columns);
        let cols = u16::try_from(columns).unwrap_or(1);
        let w = grid.width.saturating_sub(cols - 1) / cols;
        let h = (grid.height / u16::try_from(rows).unwrap_or(1)).saturating_sub(extra);
        side_for(Rect::new(0, 0, w, h))
    };
    let mut columns = 1;
    for c in 2..=n {
        if fit(c) > fit(columns) {
            columns = c;
        }
    }
    let side = u16::try_from(fit(columns)).unwrap_or(0);
    let cell_w = (grid
        .width
        .saturating_sub(u16::try_from(columns).unwrap_or(1) - 1)
        / u16::try_from(columns).unwrap_or(1))
    .max(side);
    let row_h = side / 2 + extra;
    let mut bottom = grid.y;
    for (i, (label, figure, caption)) in figures.iter().enumerate() {
        let (col, row) = (i % columns, i / columns);
        let x = grid.x + u16::try_from(col).unwrap_or(0) * (cell_w + 1);
        let y = grid.y + u16::try_from(row).unwrap_or(0) * row_h;
        if y >= grid.bottom() {
            break;
        }
        let label_rect = Rect::new(x, y, cell_w, 1).intersection(grid);
        f.render_widget(
            Paragraph::new(Line::styled(label.to_string(), BOLD)),
            label_rect,
        );
        let pic = Rect::new(x, y + 1, side, side / 2).intersection(grid);
        let drawn = picture(f, pic, s, Some(*label), figure, false, &[], 1.0, colour);
        let mut cap = wrap(&rich(caption, DIM), cell_w);
        cap.truncate(usize::from(extra - 1));
        let cap_rect = Rect::new(x, drawn.bottom(), cell_w, extra - 1).intersection(grid);
        f.render_widget(Paragraph::new(cap), cap_rect);
        bottom = bottom.max(cap_rect.bottom()).max(drawn.bottom());
    }
    bottom
}

/// A listing with line numbers, the marked lines highlighted.
fn code(
    lines: &mut Vec<Line<'static>>,
    _language: &str,
    source: &str,
    marked: &[usize],
    colour: ColourMode,
) {
    let all: Vec<&str> = source.lines().collect();
    let digits = all.len().to_string().len();
    let mark = Style::new()
        .bg(colour.color([70, 62, 20]))
        .add_modifier(Modifier::BOLD);
    for (i, text) in all.iter().enumerate() {
        let n = i + 1;
        let text = text.replace('\t', "    ");
        let number = Span::styled(format!("{n:>digits$}  "), DIM);
        let body = if marked.contains(&n) {
            Span::styled(format!("{text} "), mark)
        } else {
            Span::raw(text)
        };
        lines.push(Line::from(vec![number, body]));
    }
}

/// A question step: its pictures (the question's figure and the choices')
/// in a row at the top, then the prompt, the choices or the number field,
/// and the feedback, in `lines`. Returns the area for the text.
fn question(
    f: &mut Frame,
    inner: Rect,
    s: &mut Session,
    q: &Question,
    colour: ColourMode,
    lines: &mut Vec<Line<'static>>,
) -> Rect {
    let w = inner.width;
    let position = s.lab.position();
    let Some(state) = s.lab.current_question().cloned() else {
        lines.extend(wrap(
            &[Span::styled(
                "This question could not be drawn for you; tell your instructor.",
                Style::new().fg(RED),
            )],
            w,
        ));
        return inner;
    };
    let inst = &state.instance;
    let feedback = s.feedback.get(&position).cloned();
    // The pictures: the question's own, then the choices'.
    let mut figures: Vec<(char, Figure, bool)> = Vec::new();
    if let Some(fig) = &inst.figure {
        figures.push(('?', fig.clone(), false));
    }
    for (c, label) in inst.choices.iter().zip(LABELS) {
        if let Some(fig) = &c.figure {
            figures.push((label, fig.clone(), true));
        }
    }
    let mut text_area = inner;
    if !figures.is_empty() {
        let k = u16::try_from(figures.len()).unwrap_or(1);
        let band = (inner.height / 2)
            .max(inner.height.saturating_sub(14))
            .min(inner.height);
        let cell_w = w.saturating_sub(k - 1) / k;
        let side = side_for(Rect::new(0, 0, cell_w, band.saturating_sub(1)));
        let side16 = u16::try_from(side).unwrap_or(0);
        let mut bottom = inner.y;
        for (i, (label, fig, untitled)) in figures.iter().enumerate() {
            let x = inner.x + u16::try_from(i).unwrap_or(0) * (side16.max(8) + 2);
            let name = if *label == '?' {
                "Figure".to_string()
            } else {
                label.to_string()
            };
            let label_rect = Rect::new(x, inner.y, side16.max(8), 1).intersection(inner);
            f.render_widget(Paragraph::new(Line::styled(name, BOLD)), label_rect);
            let slot = if *label == '?' { None } else { Some(*label) };
            let pic = Rect::new(x, inner.y + 1, side16, side16 / 2).intersection(inner);
            let drawn = picture(f, pic, s, slot, fig, *untitled, &[], 1.0, colour);
            bottom = bottom.max(drawn.bottom()).max(label_rect.bottom());
        }
        let y = (bottom + 1).min(inner.bottom());
        text_area = Rect::new(inner.x, y, inner.width, inner.bottom() - y);
    }

    lines.push(Line::styled(
        if q.graded { "Question" } else { "Poll" },
        BOLD,
    ));
    lines.extend(wrap(&rich(&q.prompt, Style::new()), w));
    lines.push(Line::raw(""));
    if let Some(h) = &q.hint {
        if s.hints.contains(&position) {
            let mut spans = vec![Span::styled("Hint: ", BOLD)];
            spans.extend(rich(h, Style::new()));
            lines.extend(wrap(&spans, w));
        } else {
            lines.push(Line::styled("t shows a hint.", DIM));
        }
        lines.push(Line::raw(""));
    }
    let revealed = feedback
        .as_ref()
        .is_some_and(|f| f.revealed || f.correct == Some(true));
    if inst.numeric.is_some() {
        let unit = match &q.answer {
            Answer::Numeric { unit, .. } => unit.clone(),
            _ => String::new(),
        };
        let typed = s.typed.get(&position).cloned().unwrap_or_default();
        let mut spans = vec![
            Span::raw("Your answer: "),
            Span::styled(
                format!("{typed}▏"),
                Style::new().add_modifier(Modifier::UNDERLINED | Modifier::BOLD),
            ),
        ];
        if !unit.is_empty() {
            spans.push(Span::raw(format!(" {unit}")));
        }
        if !typed.trim().is_empty() && parse_number(&typed).is_none() {
            spans.push(Span::styled("  not a number", Style::new().fg(YELLOW)));
        }
        lines.push(Line::from(spans));
        lines.push(Line::styled(
            "Type the number ('.' or ','), Backspace corrects, Enter submits.",
            DIM,
        ));
    } else {
        let keys = quiz::choice_keys(inst.choices.len(), false);
        lines.push(Line::styled(
            if inst.multiple {
                format!("Pick every right answer (keys {keys} toggle), then submit (Enter).")
            } else {
                format!("Pick one (keys {keys}), then submit (Enter).")
            },
            DIM,
        ));
        for (i, (c, label)) in inst.choices.iter().zip(LABELS).enumerate() {
            let picked = state.selection.contains(&i);
            let mark = match (inst.multiple, picked) {
                (true, true) => "[x]",
                (true, false) => "[ ]",
                (false, true) => "(●)",
                (false, false) => "( )",
            };
            let style = if picked { BOLD } else { Style::new() };
            let mut spans = vec![Span::styled(format!("{mark} {label}. "), style)];
            if c.text.is_empty() {
                spans.push(Span::styled("(the picture above)", DIM));
            } else {
                spans.extend(rich(&c.text, style));
            }
            if revealed && inst.key.contains(&i) {
                spans.push(Span::styled("  ● right answer", Style::new().fg(GREEN)));
            }
            lines.extend(wrap(&spans, w));
        }
    }
    if let Some(fb) = &feedback {
        lines.push(Line::raw(""));
        feedback_lines(lines, q, inst, fb, w);
    }
    text_area
}

fn feedback_lines(
    lines: &mut Vec<Line<'static>>,
    q: &Question,
    inst: &crate::quiz::Instance,
    f: &Feedback,
    w: u16,
) {
    let (text, colour) = match f.correct {
        Some(true) => ("Right.".to_string(), GREEN),
        Some(false) => match f.credit {
            Some(c) if c > 0.0 => (format!("Partly right: {:.0}% credit.", c * 100.0), YELLOW),
            _ => ("Not right.".to_string(), RED),
        },
        None => (
            "Thank you: your answer is recorded.".to_string(),
            Color::Reset,
        ),
    };
    lines.push(Line::styled(text, BOLD.fg(colour)));
    if f.attempt > 1 {
        lines.push(Line::raw(format!("Attempt {}.", f.attempt)));
    }
    for (label, explanation) in &f.explanations {
        let mut spans = vec![Span::styled(format!("{label}: "), BOLD)];
        spans.extend(rich(explanation, Style::new()));
        lines.extend(wrap(&spans, w));
    }
    if let Answer::Numeric {
        explanation, unit, ..
    } = &q.answer
    {
        if (f.revealed || f.correct == Some(true))
            && let Some((value, _)) = inst.numeric
        {
            lines.push(Line::raw(
                format!("The answer is {value} {unit}")
                    .trim_end()
                    .to_string(),
            ));
        }
        lines.extend(wrap(&rich(explanation, Style::new()), w));
    }
    let next = if f.may_retry {
        "You may try again: change your answer and submit."
    } else if f.revealed {
        "The right answer is shown. Answers from now on are recorded but earn nothing."
    } else {
        "Go on with Next (→)."
    };
    lines.extend(wrap(
        &[Span::styled(
            next,
            Style::new().add_modifier(Modifier::ITALIC),
        )],
        w,
    ));
}

/// A paragraph's pieces: `*emphasis*` marks italic runs; an unmatched `*`
/// is kept as written.
fn emphasis(text: &str) -> Vec<(&str, bool)> {
    let mut out = Vec::new();
    let mut rest = text;
    while let Some(open) = rest.find('*') {
        let Some(len) = rest[open + 1..].find('*') else {
            break;
        };
        out.push((&rest[..open], false));
        out.push((&rest[open + 1..open + 1 + len], true));
        rest = &rest[open + 2 + len..];
    }
    out.push((rest, false));
    out.retain(|(s, _)| !s.is_empty());
    out
}

/// A paragraph as spans in `style`, its emphasis in italics.
fn rich(text: &str, style: Style) -> Vec<Span<'static>> {
    emphasis(text)
        .into_iter()
        .map(|(t, italic)| {
            let st = if italic {
                style.add_modifier(Modifier::ITALIC)
            } else {
                style
            };
            Span::styled(t.to_string(), st)
        })
        .collect()
}

/// The width of `s` in cells.
fn width_of(s: &str) -> usize {
    Span::raw(s).width()
}

/// `s` cut to `w` cells, with '…' if cut.
fn truncate(s: &str, w: u16) -> String {
    let w = usize::from(w);
    if width_of(s) <= w {
        return s.to_string();
    }
    let mut out = String::new();
    for c in s.chars() {
        if width_of(&out) + width_of(&c.to_string()) + 1 > w {
            break;
        }
        out.push(c);
    }
    out.push('…');
    out
}

/// Styled text broken into lines of at most `width` cells, at spaces (a
/// word longer than a line is broken anywhere). Explicit newlines break too.
pub(super) fn wrap(spans: &[Span<'_>], width: u16) -> Vec<Line<'static>> {
    let width = usize::from(width.max(1));
    let mut lines: Vec<Line<'static>> = Vec::new();
    let mut line: Vec<Span<'static>> = Vec::new();
    let mut used = 0;
    let flush =
        |line: &mut Vec<Span<'static>>, used: &mut usize, lines: &mut Vec<Line<'static>>| {
            lines.push(Line::from(std::mem::take(line)));
            *used = 0;
        };
    for span in spans {
        let style = span.style;
        for (k, part) in span.content.split('\n').enumerate() {
            if k > 0 {
                flush(&mut line, &mut used, &mut lines);
            }
            for word in words(part) {
                let ww = width_of(word);
                let space = word.starts_with(' ');
                if space {
                    // Spaces at a line's start are dropped; at its end, too.
                    if used > 0 && used + ww < width {
                        line.push(Span::styled(word.to_string(), style));
                        used += ww;
                    } else if used > 0 {
                        flush(&mut line, &mut used, &mut lines);
                    }
                    continue;
                }
                if used + ww > width && used > 0 {
                    flush(&mut line, &mut used, &mut lines);
                }
                if ww <= width {
                    line.push(Span::styled(word.to_string(), style));
                    used += ww;
                    continue;
                }
                // A word longer than the line: broken where it must be.
                let mut piece = String::new();
                for c in word.chars() {
                    let cw = width_of(&c.to_string());
                    if used + width_of(&piece) + cw > width {
                        line.push(Span::styled(std::mem::take(&mut piece), style));
                        flush(&mut line, &mut used, &mut lines);
                    }
                    piece.push(c);
                }
                used += width_of(&piece);
                line.push(Span::styled(piece, style));
            }
        }
    }
    if !line.is_empty() || lines.is_empty() {
        lines.push(Line::from(line));
    }
    // Trailing spaces left at the end of lines are harmless but trimmed.
    lines
}

/// `s` split into runs of spaces and runs of other characters.
fn words(s: &str) -> Vec<&str> {
    let mut out = Vec::new();
    let mut start = 0;
    let mut space = None;
    for (i, c) in s.char_indices() {
        let is_space = c == ' ';
        if space.is_some_and(|sp| sp != is_space) {
            out.push(&s[start..i]);
            start = i;
        }
        space = Some(is_space);
    }
    if start < s.len() {
        out.push(&s[start..]);
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    fn text(lines: &[Line<'_>]) -> Vec<String> {
        lines
            .iter()
            .map(|l| l.spans.iter().map(|s| s.content.as_ref()).collect())
            .collect()
    }

    #[test]
    fn emphasis_marks_italic_runs() {
        assert_eq!(
            emphasis("the *normal* N"),
            vec![("the ", false), ("normal", true), (" N", false)]
        );
        assert_eq!(emphasis("a * b"), vec![("a * b", false)], "unmatched");
    }

    #[test]
    fn wrapping_breaks_at_spaces_and_keeps_styles() {
        let spans = [
            Span::raw("the quick "),
            Span::styled("brown", BOLD),
            Span::raw(" fox jumps"),
        ];
        let lines = wrap(&spans, 10);
        assert_eq!(text(&lines), vec!["the quick", "brown fox", "jumps"]);
        assert_eq!(lines[1].spans[0].style, BOLD);
        assert_eq!(
            text(&wrap(&[Span::raw("abcdefghij")], 4)),
            vec!["abcd", "efgh", "ij"]
        );
        assert_eq!(text(&wrap(&[Span::raw("a\nb")], 4)), vec!["a", "b"]);
        assert_eq!(text(&wrap(&[Span::raw("")], 4)), vec![""]);
        for l in wrap(&[Span::raw("θ·N ≥ 0 and some more words here")], 7) {
            assert!(l.width() <= 7, "{l:?}");
        }
    }

    #[test]
    fn values_have_the_steps_decimals() {
        assert_eq!(fixed(0.1234, 0.01), "0.12");
        assert_eq!(fixed(135.0, 1.0), "135");
        assert_eq!(fixed(0.05, 0.002), "0.050");
        assert_eq!(trim_float(1.0), "1");
        assert_eq!(trim_float(1.26), "1.26");
    }

    #[test]
    fn gauge_marks_the_value() {
        assert_eq!(gauge(0.0, 0.0, 1.0), "●───────────");
        assert_eq!(gauge(1.0, 0.0, 1.0), "━━━━━━━━━━━●");
        assert_eq!(gauge(5.0, 0.0, 1.0), "━━━━━━━━━━━●", "clamped");
    }
}
