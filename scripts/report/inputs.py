"""Reading the results folder's files robustly: CSVs with a known header (each problem reported
with file and line, bad rows ignored; a column may be optional so that older folders still
read), plain text files, config.yaml's flattened keys and the variant names."""
import csv
import io
import os
import re

# Input files and their columns (name, type)
METRICS_COLUMNS = [("run_id", str), ("unit", str), ("method", str), ("scale", int),
                   ("variant", str), ("seed", int), ("episode", int), ("phase", str),
                   ("metric", str), ("value", float)]


def opt_int(cell):
    """An integer, or None for an empty cell (a seed a runner may leave blank)."""
    return int(cell) if cell != "" else None


# training_curves.csv and units.csv gained a seed column after variant; folders written before
# it have no such column, and their rows read with seed None (one run per unit, seed unknown).
CURVES_COLUMNS = [("run_id", str), ("unit", str), ("method", str), ("scale", int),
                  ("variant", str), ("seed", opt_int), ("step", int), ("tag", str),
                  ("value", float)]
GAPS_COLUMNS = [("instance", str), ("seed", int), ("tasks", int), ("uavs", int),
                ("method", str), ("objective", float), ("optimum", float),
                ("gap_percent", float), ("unit", str), ("training", str)]
UNITS_COLUMNS = [("unit", str), ("method", str), ("scale", int), ("variant", str),
                 ("seed", opt_int), ("status", str), ("wall_s", float)]
def flag(cell):
    """methods.csv's yes/no columns: 1 or 0."""
    if cell not in ("0", "1"):
        raise ValueError("not 0 or 1")
    return cell == "1"


METHODS_COLUMNS = [("name", str), ("label", str), ("learns", flag), ("distributed", flag),
                   ("in_paper", flag)]
OPTIONAL_COLUMNS = ("seed",)  # of CURVES_COLUMNS and UNITS_COLUMNS
GAPS_OPTIONAL_COLUMNS = ("unit", "training")  # absent before training seeds


def printable(text, limit=60):
    """A snippet of input for a message: non-printable characters as '?', at most limit chars."""
    text = "".join(c if c.isprintable() and c != "\ufffd" else "?" for c in text)
    return text if len(text) <= limit else text[:limit] + "..."


class Problem:
    def __init__(self, file, line, message):
        self.file, self.line, self.message = file, line, message

    def __str__(self):
        where = f"{self.file}:{self.line}" if self.line else self.file
        return f"{where}: {self.message}"


class Table:
    """One CSV input: status 'ok', 'missing' or 'unusable'; rows of dicts with '_line'."""

    def __init__(self, name):
        self.name = name
        self.status = "missing"
        self.rows = []
        self.problems = []
        self.ignored_rows = 0
        self.reason = ""
        self.absent = []  # optional columns the header does not have

    def problem(self, line, message, row_ignored=True):
        self.problems.append(Problem(self.name, line, message))
        if row_ignored:
            self.ignored_rows += 1

    def unusable(self, line, message):
        self.status = "unusable"
        self.reason = message.split(":")[0]
        self.rows = []
        self.problems.append(Problem(self.name, line, message))


def read_table(folder, name, columns, validate=None, optional=()):
    """The table of folder/name; columns named in optional may be absent from the header (their
    value is then None in every row, and t.absent lists them)."""
    t = Table(name)
    path = os.path.join(folder, name)
    if not os.path.exists(path):
        t.reason = "file not found"
        return t
    try:
        with open(path, "rb") as f:
            raw = f.read()
    except OSError as e:
        t.unusable(0, f"cannot read: {e}")
        return t
    text, bad_lines = _decode(t, raw)
    if text.startswith("\ufeff"):
        text = text[1:]
    if not text.strip():
        t.unusable(1, "empty file (no header)")
        return t
    truncated = not text.endswith("\n")
    records = _records(t, text)
    if truncated and records:
        start, _, row = records.pop()
        if start == 1:
            t.unusable(1, "truncated: the header line has no line break and nothing follows")
            return t
        t.problem(start, "truncated last line (the file does not end with a line break): "
                         f"'{printable(','.join(row))}' ignored")
    header_line, _, header = records[0]
    header = [h.strip() for h in header]
    index = _column_index(t, header_line, header, columns, optional)
    if index is None:
        return t
    t.status = "ok"
    for start, end, row in records[1:]:
        rec = _typed_row(t, start, end, row, header, columns, index, bad_lines)
        if rec is None:
            continue
        if validate is not None:
            msg = validate(rec)
            if msg:
                t.problem(start, msg + "; row ignored")
                continue
        t.rows.append(rec)
    return t


def _decode(t, raw):
    """(text, numbers of the lines with undecodable bytes) of a file's bytes."""
    bad_lines = set()
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError as e:
        line = raw[:e.start].count(b"\n") + 1
        t.problem(line, f"invalid UTF-8 (byte {e.start}); rows with undecodable bytes ignored",
                  row_ignored=False)
        text = raw.decode("utf-8", errors="replace")
        for i, ln in enumerate(text.split("\n"), start=1):
            if "\ufffd" in ln:
                bad_lines.add(i)
    return text, bad_lines


def _records(t, text):
    """Records with the physical line each starts on: [(first line, last line, fields)]."""
    records = []
    reader = csv.reader(io.StringIO(text, newline=""))
    prev_end = 0
    while True:
        try:
            row = next(reader)
        except StopIteration:
            break
        except csv.Error as e:
            t.problem(prev_end + 1, f"CSV syntax error: {e}")
            prev_end = reader.line_num
            continue
        records.append((prev_end + 1, reader.line_num, row))
        prev_end = reader.line_num
    return records


def _column_index(t, header_line, header, columns, optional=()):
    """Column name -> field index (None for an absent optional column), or None (and the table
    unusable) if a required column is missing."""
    t.absent = [c for c, _ in columns if c in optional and c not in header]
    expected = [c for c, _ in columns if c not in t.absent]
    if header != expected:
        missing = [c for c in expected if c not in header]
        if missing:
            got = printable(",".join(header), 120)
            t.unusable(header_line, f"bad header: expected '{','.join(expected)}', got "
                                    f"'{got}' (missing: {', '.join(missing)})")
            return None
        got = printable(",".join(header), 200)
        t.problem(header_line, f"header '{got}' differs from the expected "
                               f"'{','.join(expected)}'; columns matched by name",
                  row_ignored=False)
    return {c: (header.index(c) if c in expected else None) for c, _ in columns}


def _typed_row(t, start, end, row, header, columns, index, bad_lines):
    """The record of one row as a dict with '_line', or None (a blank or ignored row)."""
    if not row or (len(row) == 1 and not row[0].strip()):
        return None  # blank line
    if start in bad_lines:
        t.problem(start, "undecodable bytes; row ignored")
        return None
    if len(row) != len(header):
        span = f" (spans lines {start}–{end}: an unbalanced quote?)" if end > start else ""
        t.problem(start, f"{len(row)} fields, expected {len(header)}{span}; row ignored")
        return None
    rec = {"_line": start}
    for c, typ in columns:
        if index[c] is None:
            rec[c] = None  # an optional column this file does not have
            continue
        cell = row[index[c]].strip()
        if typ is str:
            rec[c] = cell
            continue
        try:
            if typ in (int, opt_int, flag):
                rec[c] = typ(cell)
            else:
                if cell == "":
                    raise ValueError
                rec[c] = float(cell)
        except ValueError:
            kind = {int: "an integer", opt_int: "an integer", flag: "0 or 1"}.get(typ, "a number")
            t.problem(start, f"column '{c}': '{printable(cell, 40)}' is not {kind}; row ignored")
            return None
    return rec


def validate_metric_row(rec):
    for c in ("unit", "method", "metric"):
        if not rec[c]:
            return f"empty '{c}'"
    if rec["phase"] not in ("train", "eval"):
        return f"phase {rec['phase']!r} is not 'train' or 'eval'"
    if rec["scale"] <= 0:
        return f"scale {rec['scale']} is not positive"
    if rec["episode"] < 0:
        return f"episode {rec['episode']} is negative"
    return None


def validate_curve_row(rec):
    for c in ("unit", "method", "tag"):
        if not rec[c]:
            return f"empty '{c}'"
    if rec["step"] < 0:
        return f"step {rec['step']} is negative"
    return None


# The results format this report reads (format.txt, written by `couav experiment`; CHANGELOG.md
# says what each changed). A folder without format.txt predates the versions: it is format 1.
RESULTS_FORMAT = 1
FORMAT_LINE = re.compile(r"^couav results format (\d+)\n?$")


def results_format(text):
    """The format number of format.txt's text: 1 (the first) if there is none; None if the
    text is not a format line."""
    if text is None:
        return 1
    m = FORMAT_LINE.match(text)
    return int(m.group(1)) if m else None


def read_text(folder, name):
    path = os.path.join(folder, name)
    try:
        with open(path, "rb") as f:
            return f.read().decode("utf-8", errors="replace")
    except OSError:
        return None


def flatten_yaml(text):
    """Dotted keys -> scalar text of a YAML mapping as couav's config dump writes it (indented
    'key: value  # comment'). Lists and anything fancier are kept as their text."""
    out = {}
    stack = []  # (indent, key)
    for line in text.splitlines():
        if not line.strip() or line.lstrip().startswith("#"):
            continue
        m = re.match(r"^(\s*)([A-Za-z0-9_.\-]+):\s*(.*?)\s*$", line)
        if not m:
            continue
        indent, key, value = len(m.group(1)), m.group(2), m.group(3)
        if " #" in value or value.startswith("#"):
            value = value.split("#", 1)[0].strip() if value.startswith("#") else \
                value[:value.index(" #")].strip()
        while stack and stack[-1][0] >= indent:
            stack.pop()
        path = ".".join([k for _, k in stack] + [key])
        if value == "":
            stack.append((indent, key))
        else:
            out[path] = value.strip("'\"")
    return out


def parse_variant(variant):
    """'profile=geo;loss=0.1;T0=10' -> {'profile': 'geo', 'loss': 0.1, 't0': 10.0}."""
    out = {}
    if variant in ("", "default"):
        return out
    for part in variant.split(";"):
        if "=" not in part:
            if part.strip():
                out[part.strip().lower()] = True
            continue
        k, v = part.split("=", 1)
        k = k.strip().lower()
        v = v.strip()
        try:
            out[k] = float(v)
        except ValueError:
            out[k] = v.lower()
    return out
