"""Formatting numbers and markdown tables, and writing files atomically."""
import math
import os
import tempfile


def fmt_num(x, digits=4):
    if x is None or (isinstance(x, float) and math.isnan(x)):
        return "n/a"
    if isinstance(x, float) and math.isinf(x):
        return "inf" if x > 0 else "-inf"
    if x == 0:
        return "0"
    if abs(x) >= 1e6 or abs(x) < 1e-3:
        return f"{x:.{digits - 1}e}"
    dec = max(0, digits - 1 - int(math.floor(math.log10(abs(x)))))
    return f"{x:.{dec}f}"


def decimals_for(half):
    """Decimals that show two significant digits of the CI half-width."""
    if not math.isfinite(half) or half <= 0:
        return None
    return min(8, max(0, 1 - int(math.floor(math.log10(half)))))


def fmt_ci(s, with_n=False):
    """'mean ± half' (two significant digits of the half-width), 'not run' for no data."""
    if s is None or s.n == 0:
        return "not run"
    if not s.has_ci:
        text = f"{fmt_num(s.mean)} (no CI)"
    elif s.half == 0:
        text = f"{s.mean:.6g} ± 0"
    else:
        dec = decimals_for(s.half)
        if abs(s.mean) >= 1e6 or abs(s.half) >= 1e6:
            text = f"{s.mean:.4g} ± {s.half:.2g}"
        else:
            text = f"{s.mean:.{dec}f} ± {s.half:.{dec}f}"
    if with_n:
        text += f" (n={s.n})"
    return text


def md_table(header, rows):
    out = ["| " + " | ".join(str(c).replace("|", "\\|") for c in header) + " |",
           "|" + "|".join("---" if i == 0 else "---:" for i in range(len(header))) + "|"]
    for r in rows:
        out.append("| " + " | ".join(str(c).replace("|", "\\|") for c in r) + " |")
    return out


# ----------------------------------------------------------------------------------------------
# Atomic output

def write_atomically(path, data):
    """Write bytes to a temporary file in the same folder, fsync, os.replace, fsync the folder."""
    folder = os.path.dirname(os.path.abspath(path))
    os.makedirs(folder, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix="." + os.path.basename(path) + ".", suffix=".tmp",
                               dir=folder)
    try:
        with os.fdopen(fd, "wb") as f:
            f.write(data)
            f.flush()
            os.fsync(f.fileno())
        os.replace(tmp, path)
    except BaseException:
        try:
            os.unlink(tmp)
        except OSError:
            pass
        raise
    try:
        dfd = os.open(folder, os.O_RDONLY)
        try:
            os.fsync(dfd)
        finally:
            os.close(dfd)
    except OSError:
        pass
