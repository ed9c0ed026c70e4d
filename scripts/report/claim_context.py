"""What every claim function shares: the verdict lines (Claims), the context a claim reads and
adds to (ClaimContext), and the pairs of the paper's claimed ordering."""
from report.methods import PAPER_ORDER, name_of
from report.output import fmt_ci


class Claims:
    def __init__(self):
        self.lines = []  # (verdict, id, text)

    def add(self, verdict, cid, text):
        self.lines.append((verdict, cid, text))

    def markdown(self):
        return [f"- **{v}** `{cid}` — {text}" for v, cid, text in self.lines]


def s_text(method, s):
    return f"{name_of(method)} {fmt_ci(s)}" if s and s.n else f"{name_of(method)} not run"


def ordering_pairs():
    """All pairs (better, worse) implied by the chain, with whether the relation is >~."""
    pairs = []
    for i in range(len(PAPER_ORDER)):
        for j in range(i + 1, len(PAPER_ORDER)):
            a, b = PAPER_ORDER[i], PAPER_ORDER[j]
            pairs.append((a, b, (a, b) == ("sac", "couav-pro")))
    return pairs


def pair_label(a, b, approx):
    return f"{name_of(a)} {'≳' if approx else '>'} {name_of(b)}"


class ClaimContext:
    """What every claim function reads (data, the eval scales) and adds to (claims, notes,
    the reasons to explain, the pairwise table of the ordering)."""

    def __init__(self, data, claims, notes):
        self.data, self.claims, self.notes = data, claims, notes
        self.scales = data.scales("eval")
        self.reasons = set()
        self.pair_tables = {}
