//! "Did you mean": the word a misspelt one most likely stands for, among the words valid
//! where it stands.
//!
//! Words are compared by edits (a letter added, dropped, changed, or two neighbours swapped:
//! `moevJ` is one edit from `moveJ`); a difference of case alone is no edit. Among candidates
//! as near, the one the word begins (or that begins the word) wins: `of` is one edit from both
//! `on` and `off`, and is how `off` starts. Then the one sharing the longest start, then the
//! one nearest in length, then the first given: callers list the likelier words first.

/// Edits between two words, with a case-only difference counted as none.
pub(crate) fn distance(a: &str, b: &str) -> usize {
    if a.eq_ignore_ascii_case(b) {
        0
    } else {
        strsim::osa_distance(a, b)
    }
}

/// The most edits a word of `n` characters may be from what it is taken to mean.
fn allowed(n: usize) -> usize {
    match n {
        0..=2 => 1,
        3..=7 => 2,
        _ => 3,
    }
}

/// The candidate `word` most likely means, if one is near enough; never `word` itself.
pub(crate) fn closest<'a>(
    word: &str,
    candidates: impl IntoIterator<Item = &'a str>,
) -> Option<&'a str> {
    let lower = word.to_ascii_lowercase();
    candidates
        .into_iter()
        .enumerate()
        .filter(|(_, c)| *c != word && !c.is_empty())
        .map(|(k, c)| {
            let d = distance(word, c);
            let lc = c.to_ascii_lowercase();
            let related = lc.starts_with(&lower) || lower.starts_with(&lc);
            let shared = lc
                .chars()
                .zip(lower.chars())
                .take_while(|(x, y)| x == y)
                .count();
            let lengths = c.chars().count().abs_diff(word.chars().count());
            ((d, !related, usize::MAX - shared, lengths, k), c)
        })
        .filter(|((d, ..), c)| *d <= allowed(word.chars().count()) && *d < c.chars().count().max(2))
        .min_by_key(|(key, _)| *key)
        .map(|(_, c)| c)
}

/// The nearest candidate however far (for a slot with few words, where any guess helps), by
/// the same order as [`closest`].
pub(crate) fn nearest<'a>(
    word: &str,
    candidates: impl IntoIterator<Item = &'a str> + Clone,
) -> Option<&'a str> {
    closest(word, candidates.clone()).or_else(|| {
        candidates
            .into_iter()
            .enumerate()
            .filter(|(_, c)| *c != word)
            .min_by_key(|(k, c)| (distance(word, c), *k))
            .map(|(_, c)| c)
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_word_that_begins_a_candidate_wins_a_tie() {
        assert_eq!(closest("of", ["on", "off"]), Some("off"));
        assert_eq!(closest("onn", ["on", "off"]), Some("on"));
        assert_eq!(closest("ss", ["ms", "s"]), Some("s"));
    }

    #[test]
    fn swapped_letters_are_one_edit() {
        assert_eq!(closest("moevJ", ["moveL", "moveJ"]), Some("moveJ"));
        assert_eq!(closest("no", ["at", "on"]), Some("on"));
        assert_eq!(closest("jiont", ["joint", "linear"]), Some("joint"));
    }

    #[test]
    fn case_alone_is_near_and_far_words_are_not_suggested() {
        assert_eq!(closest("MoveJ", ["moveJ"]), Some("moveJ"));
        assert_eq!(closest("banana", ["moveJ", "wait"]), None);
        assert_eq!(closest("wait", ["wait"]), None);
        assert_eq!(closest("x", ["z"]), Some("z"));
        assert_eq!(nearest("lefty", ["left", "right"]), Some("left"));
        assert!(nearest("sideways", ["left", "right"]).is_some());
    }
}
