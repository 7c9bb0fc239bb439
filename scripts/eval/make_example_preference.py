#!/usr/bin/env python3
"""Writes crates/torso-eval/examples-data/preference.csv: synthetic answers to the paper's six
experiment-specific questions (5-point Likert) for ten riders and the path task, built so that
the counts follow the directions the paper reports (§ Experiment-specific questions and
interview): more riders gave torso control the higher score for naturalness (q1), enjoyment
(q2) and usefulness (q6); the joystick was rated better for safety (q3), comfort (q4) and
demand (q5). q4 ("I felt uncomfortable ...") and q5 ("... very demanding") are negatively
worded, so "the joystick rated better" there means the torso got the higher score.

Counting rule (SPEC §5): per question and rider the interface scored higher gets 1, a tie gives
both 1. The paper prints no counts, only the directions: the counts below are invented.

    python3 scripts/eval/make_example_preference.py
"""

import random
from pathlib import Path

# (torso, joystick, ties) per question: torso + joystick = riders + ties.
TARGETS = {
    "q1": (7, 4, 1),  # natural: torso
    "q2": (8, 3, 1),  # enjoyable: torso
    "q3": (3, 8, 1),  # safe: joystick
    "q4": (7, 5, 2),  # uncomfortable: torso higher, i.e. the joystick felt more comfortable
    "q5": (8, 4, 2),  # demanding: torso higher, i.e. the joystick was less demanding
    "q6": (7, 4, 1),  # useful: torso
}
RIDERS = 10
OUT = Path(__file__).resolve().parents[2] / "crates/torso-eval/examples-data/preference.csv"


def answers(rng, outcome):
    """(torso, joystick) scores 1..5 with the given outcome: 't' torso higher, 'j', '='."""
    if outcome == "=":
        s = rng.randint(2, 5)
        return s, s
    hi = rng.randint(3, 5)
    lo = rng.randint(max(1, hi - 3), hi - 1)
    return (hi, lo) if outcome == "t" else (lo, hi)


def main():
    rng = random.Random(20240611)
    table = {q: [] for q in TARGETS}
    for q, (torso, joystick, ties) in TARGETS.items():
        assert torso + joystick == RIDERS + ties, q
        outcomes = ["t"] * (torso - ties) + ["j"] * (joystick - ties) + ["="] * ties
        assert len(outcomes) == RIDERS, q
        rng.shuffle(outcomes)
        table[q] = [answers(rng, o) for o in outcomes]
    lines = [
        "# Synthetic example data (not the paper's): invented answers whose counts follow the",
        "# directions the paper reports; written by scripts/eval/make_example_preference.py.",
        "participant,interface,task," + ",".join(TARGETS),
    ]
    for i in range(RIDERS):
        for k, interface in enumerate(["torso", "joystick"]):
            cells = [str(table[q][i][k]) for q in TARGETS]
            lines.append(f"P{i + 1:02d},{interface},path," + ",".join(cells))
    OUT.write_text("\n".join(lines) + "\n")
    print(f"wrote {OUT}")


if __name__ == "__main__":
    main()
