"""The generator: committed modules fresh, byte-reproducible, floats equal to the exact fractions,
every slice line checkable from its comment, the kernel stating its copy map and size rules, the
signature over the generator's sources, the cost guard and the ``pdcouple codegen`` command."""
from __future__ import annotations

import argparse
import ast
import importlib
import json
import os
import re
import shutil
import subprocess
import sys
from fractions import Fraction
from pathlib import Path

import numpy as np
import pytest

from pdcouple.codegen_cli import add_codegen_arguments, run_codegen
from pdcouple.numeric import kernels
from pdcouple.symbolic import codegen, provenance
from pdcouple.symbolic.errors import InputError
from pdcouple.symbolic.layouts import build_layout, check_sizes, dof_count, row_count, size_rules
from pdcouple.symbolic.names import kernel_name, parse_kernel_name

SHIPPED = sorted(p for p in codegen.SHIPPED_DIR.glob("*.py") if p.name != "__init__.py")
PRETTY = {"1": "", "E/h": "E/h", "E/h**2": "E/h²", "K/h": "K/h", "K/h**2": "K/h²"}


def _shipped(path: Path):
    return kernels.load_verified(path, *parse_kernel_name(path.stem))


def _value(text: str) -> tuple[Fraction, str]:
    """'-11/6 · K/h' → (Fraction(-11, 6), 'K/h'); '-1' → (Fraction(-1), '')."""
    value, _, scale = text.partition(" · ")
    return Fraction(value), scale


def test_committed_modules_are_fresh():
    """`pdcouple codegen --check` exits 0 on the committed tree (and 1 when one is stale)."""
    out = subprocess.run([sys.executable, "-m", "pdcouple.cli", "codegen", "--check"], capture_output=True, text=True)
    assert out.returncode == 0, out.stdout + out.stderr


def test_check_detects_stale_corrupt_and_missing_modules(tmp_path):
    codegen.write_shipped(tmp_path)
    assert codegen.check_shipped(tmp_path) == []
    path = tmp_path / "mscm_text_mixed_m4.py"
    path.write_text(path.read_text().replace("V[1]", "V[2]", 1))
    assert codegen.check_shipped(tmp_path) == ["stale mscm_text_mixed_m4.py"]
    codegen.write_shipped(tmp_path)
    lines = (tmp_path / "vhcm_mixed_m2.py").read_text().split("\n")
    lines[0] = lines[0].replace("(sympy ", "(sympy 0.")
    (tmp_path / "vhcm_mixed_m2.py").write_text("\n".join(lines))
    assert codegen.check_shipped(tmp_path) == ["corrupt vhcm_mixed_m2.py"]
    (tmp_path / "fdm_mixed.py").unlink()
    assert "missing fdm_mixed.py" in codegen.check_shipped(tmp_path)


def test_generation_is_byte_reproducible():
    for cached in (False, True):
        a = codegen.generate("VHCM", "dirichlet", 5, cached=cached)
        assert a == codegen.generate("VHCM", "dirichlet", 5, cached=cached)
        assert "DO NOT EDIT" in a and "Signature: sha256:" in a and "import numpy as np" in a
        assert ("Regenerate with `pdcouple codegen`" in a) is not cached
        assert ("regenerated automatically" in a) is cached
    assert codegen.generate("FDM", "mixed", 7) == codegen.generate("FDM", "mixed", 1)


@pytest.mark.parametrize("name", ["mscm_published_mixed_m8", "vhcm_dirichlet_m3", "fdm_mixed", "mdcm_mixed_m1"])
def test_floats_equal_exact_fractions_bit_for_bit(name):
    mod = _shipped(codegen.SHIPPED_DIR / f"{name}.py")
    assert len(mod.EXACT) == len(mod.COEFF)
    for (p, q), value in zip(mod.EXACT, mod.COEFF):
        assert float(Fraction(p, q)) == value
        assert Fraction(value) == Fraction(p, q) or q not in (1, 2, 4, 8)


@pytest.mark.parametrize("path", SHIPPED, ids=lambda p: p.stem)
def test_every_slice_comment_states_its_entry(path):
    """Each `ab[...] = V[i]  # value · scale   term: weight w at k±o` line: the value and scale are
    EXACT[i] and SCALES[SCALE_OF[i]], the value is the term's sign times its stencil weight, and the
    block comment above it names an equation."""
    mod = _shipped(path)
    slice_line = re.compile(r"^    ab\[.*\] \+?= V\[(\d+)\](.*?)  # (\S+(?: · \S+)?)   (-?)(?:[EK]·)?(\S+?)"
                            r"(?:: weight (\S+))? at k")
    block = None
    checked = 0
    for line in path.read_text().split("\n"):
        if line.startswith("    # eq. "):
            block = line
        match = slice_line.match(line)
        if line.startswith("    ab[") and "= V[i]" not in line and "V[FAMILY" not in line:
            assert match, line
        if not match:
            continue
        i, modulus, text, sign, _, weight = match.groups()
        value, scale = _value(text)
        i = int(i)
        assert value == Fraction(*mod.EXACT[i]) and scale == PRETTY[mod.SCALES[mod.SCALE_OF[i]]], line
        # a bond's entry is half its weight times E_k ± E_{k+o} (symbolic.kernel_spec)
        bond = re.fullmatch(r" \* \(E\[.*\] [-+] E\[.*\]\)", modulus) is not None
        assert modulus in ("", ) or bond or re.fullmatch(r" \* E\[[^]]*\]", modulus), line
        assert (scale == "") == (modulus == ""), line
        assert value == (-1 if sign else 1) * Fraction(weight or 1) / (2 if bond else 1), line
        assert block is not None and re.match(r"    # eq\. ([0-9]|ext\. §)", block)
        checked += 1
    assert checked >= (2 if mod.METHOD == "PD" and mod.BC == "dirichlet" else 5)


@pytest.mark.parametrize("name", ["mscm_published_mixed_m4", "vhcm_dirichlet_m3", "mscm_text_dirichlet_m1"])
def test_clip_and_family_comments_list_their_values(name):
    path = codegen.SHIPPED_DIR / f"{name}.py"
    mod, lines = _shipped(path), path.read_text().split("\n")
    tables = 0
    for j, line in enumerate(lines):
        shift = re.match(r"^    # shift ([+-]\d+): (.*)$", line)
        family = re.match(r"^    (\(.*\)),  # q = (\d+): ?(.*)$", line)
        if shift:
            pairs = ast.literal_eval(lines[j + 1].split(": ", 1)[1].rstrip(","))
            stated = [item.split(": ") for item in shift.group(2).split(", ")]
        elif family:
            row = ast.literal_eval(family.group(1))
            pairs = [(o - mod.M, i) for o, i in enumerate(row) if i >= 0]
            stated = [item.split(": ") for item in family.group(3).split(", ")] if pairs else []
        else:
            continue
        tables += 1
        assert len(stated) == len(pairs)
        for (o, i), (node, text) in zip(pairs, stated):
            assert node == (f"k{o:+d}" if o else "k")
            assert _value(text) == (Fraction(*mod.EXACT[i]), PRETTY[mod.SCALES[mod.SCALE_OF[i]]])
    assert tables >= 3


def _at(form, sizes) -> int:
    """A linear form (c1, c2, c3, c0) of the kernel's data at the sizes (n1, nd, n2)."""
    return sum(c * v for c, v in zip(form, (*sizes, 1)))


def _valid_sizes(mod, m: int):
    for sizes in ((m + 3, 2 * m + 3, m + 3), (2 * m + 4, 3, m + 2), (m + 1, 1, m + 1), (3 * m + 5, 4 * m + 1, 2 * m + 7)):
        if mod.size_violation(*sizes) is None:
            yield sizes


@pytest.mark.parametrize("path", SHIPPED, ids=lambda p: p.stem)
def test_copy_nodes_state_the_map_of_the_copies(path):
    mod = _shipped(path)
    layout = build_layout(mod.METHOD, mod.BC, mod.M, mod.VARIANT)
    tried = 0
    for sizes in _valid_sizes(mod, mod.M):
        nodes = mod.copy_nodes(*sizes)
        assert nodes.dtype == np.int64 and len(nodes) == mod.size(*sizes) == dof_count(layout, *sizes)
        grid = mod.to_grid(*sizes, np.arange(mod.size(*sizes)))
        assert np.array_equal(nodes[grid], np.arange(sum(sizes) + 1))
        expected = [np.arange(_at(first, sizes), _at(last, sizes) + 1) for _, first, last in mod.COPIES]
        assert np.array_equal(nodes, np.concatenate(expected)) and _at(mod.SIZE_FORM, sizes) == len(nodes)
        tried += 1
    assert tried >= 2


@pytest.mark.parametrize("name", ["mscm_published_mixed_m4", "mscm_text_dirichlet_m2", "vhcm_mixed_m3",
                                  "mdcm_dirichlet_m1", "fdm_mixed"])
def test_size_violation_agrees_with_check_sizes(name):
    mod = _shipped(codegen.SHIPPED_DIR / f"{name}.py")
    layout = build_layout(mod.METHOD, mod.BC, mod.M, mod.VARIANT)
    assert [rule[:2] for rule in mod.SIZE_RULES] == [(r.coeffs, r.bound) for r in size_rules(layout)]
    for n1 in range(0, 8):
        for nd in range(0, 4):
            for n2 in range(0, 8):
                reason = mod.size_violation(n1, nd, n2)
                try:
                    check_sizes(layout, n1, nd, n2)
                    assert reason is None
                except InputError as exc:
                    assert exc.rule == reason


def test_signature_covers_the_generator_sources(tmp_path):
    files = provenance.generator_files()
    assert {"layouts.py", "stencils.py", "kernel_spec.py", "render.py", "printing.py", "codegen.py", "names.py",
            "provenance.py"} <= set(files)
    assert "modeling_error.py" not in files and "taylor.py" not in files
    copy = tmp_path / "symbolic"
    shutil.copytree(provenance.GENERATOR_DIR, copy, ignore=shutil.ignore_patterns("__pycache__"))
    assert provenance.generator_digest(copy) == provenance.generator_digest()
    (copy / "modeling_error.py").write_text("# not part of the generator\n")
    assert provenance.generator_digest(copy) == provenance.generator_digest()
    (copy / "render.py").write_text((copy / "render.py").read_text() + "\n# an edit\n")
    changed = provenance.generator_digest(copy)
    assert changed != provenance.generator_digest()
    assert provenance.expected_signature("MSCM", "mixed", 2, "text", changed) != \
        provenance.expected_signature("MSCM", "mixed", 2, "text")
    sigs = {provenance.expected_signature(*k) for k in (("MSCM", "mixed", 2, "text"), ("MSCM", "mixed", 2, "published"),
                                                         ("MSCM", "mixed", 3, "text"), ("MSCM", "dirichlet", 2, "text"),
                                                         ("VHCM", "mixed", 2, "text"))}
    assert len(sigs) == 5
    assert provenance.expected_signature("VHCM", "mixed", 2, "published") == \
        provenance.expected_signature("VHCM", "mixed", 2, "text")


@pytest.mark.parametrize("path", SHIPPED[::7], ids=lambda p: p.stem)
def test_shipped_header_carries_signature_and_content_hash(path):
    data = path.read_bytes()
    inputs = parse_kernel_name(path.stem)
    sig = provenance.expected_signature(*inputs)
    assert f"Signature: sha256:{sig}".encode() in data and f'SIGNATURE = "{sig}"'.encode() in data
    assert data.split(b"\n")[1] == provenance.CONTENT_PREFIX + provenance.content_hash(data).encode()
    assert provenance.verify_source(data, *inputs) == data.decode()
    assert kernel_name(*inputs[:3], inputs[3]) == path.stem


def test_hand_edited_shipped_kernel_is_refused(tmp_path):
    source = codegen.SHIPPED_DIR / "mscm_published_mixed_m4.py"
    text = source.read_text()
    edited = text.replace("    (-11, 6),\n", "    (-11, 5),\n", 1)
    assert edited != text
    path = tmp_path / source.name
    path.write_text(edited)
    with pytest.raises(kernels.KernelMismatch, match="content hash"):
        kernels.load_verified(path, "MSCM", "mixed", 4, "published")
    path.write_text(provenance.stamp(edited))        # a consistent content hash is not enough
    shutil.copy(source, tmp_path / "other.py")
    with pytest.raises(kernels.KernelMismatch, match="signature"):
        kernels.load_verified(tmp_path / "other.py", "MSCM", "mixed", 5, "published")
    assert kernels.load_verified(tmp_path / "other.py", "MSCM", "mixed", 4, "published").EXACT == \
        ast.literal_eval(re.search(r"EXACT = (\(.*?\n\))", text, re.S).group(1))


def test_import_by_package_name_is_verified(tmp_path, monkeypatch):
    name = "pdcouple.numeric._generated.vhcm_mixed_m2"
    module = importlib.import_module(name)
    assert isinstance(module.__loader__, kernels._VerifiedLoader) and module.SIGNATURE
    assert sys.meta_path[0] is kernels.VerifiedFinder
    fake = tmp_path / "_generated"
    fake.mkdir()
    text = (codegen.SHIPPED_DIR / "vhcm_mixed_m2.py").read_text()
    (fake / "vhcm_mixed_m2.py").write_text(text.replace("V[4]", "V[5]", 1))
    monkeypatch.setattr(kernels, "SHIPPED_DIR", fake)
    monkeypatch.delitem(sys.modules, name)
    with pytest.raises(kernels.KernelMismatch):
        importlib.import_module(name)
    assert name not in sys.modules


def test_cost_guard_refuses_quickly_and_names_the_largest_m():
    with pytest.raises(InputError) as exc:
        codegen.check_generation("VHCM", 4096)
    assert exc.value.argument == "--m" and "would take about" in exc.value.rule
    for method in ("MDCM", "MSCM", "VHCM"):
        top = codegen.largest_m(method)
        assert f"largest m accepted for {method} is {top}" in str(
            pytest.raises(InputError, codegen.check_generation, method, top + 1, "m").value)
        codegen.check_generation(method, top)
        codegen.check_generation(method, 8)
        estimates = [codegen.estimate_seconds(method, m) for m in (1, 4, 16, 64, 256, 1024, 4096)]
        assert estimates == sorted(estimates)
    assert codegen.largest_m("FDM") is None
    codegen.check_generation("FDM", 10**6)


@pytest.mark.parametrize("umask, mode", [(0o022, 0o644), (0o077, 0o600), (0o002, 0o664)])
def test_written_modules_respect_the_umask(tmp_path, umask, mode):
    old = os.umask(umask)
    try:
        codegen.atomic_write(tmp_path / "sub" / "x.py", "x = 1\n")
    finally:
        os.umask(old)
    assert (tmp_path / "sub" / "x.py").stat().st_mode & 0o777 == mode
    assert not list((tmp_path / "sub").glob("*.tmp"))


def _args(*argv):
    return add_codegen_arguments(argparse.ArgumentParser()).parse_args(list(argv))


def test_codegen_show_prints_the_source(capsys):
    assert run_codegen(_args("show", "--method", "MSCM", "--m", "4", "--bc", "mixed")) == 0
    shipped = (codegen.SHIPPED_DIR / "mscm_text_mixed_m4.py").read_text()
    assert codegen._without_version(capsys.readouterr().out) == codegen._without_version(shipped)
    assert run_codegen(_args("show", "--method", "VHCM", "--m", "3", "--json")) == 0
    record = json.loads(capsys.readouterr().out)
    assert set(record) == {"method", "bc", "m", "variant", "signature", "source"}
    assert record["signature"] == provenance.expected_signature("VHCM", "mixed", 3)
    assert record["source"] == codegen.generate("VHCM", "mixed", 3)


def test_codegen_show_refuses_a_huge_m_and_bad_words():
    with pytest.raises(InputError) as exc:
        run_codegen(_args("show", "--method", "VHCM", "--m", "4096"))
    assert exc.value.argument == "--m" and "largest m accepted" in exc.value.rule
    for argv, argument in ((("show", "--method", "XYZ"), "--method"), (("show", "--bc", "free"), "--bc"),
                           (("show", "--m", "0"), "--m"), (("show", "--variant", "odd"), "--variant")):
        with pytest.raises(InputError) as exc:
            run_codegen(_args(*argv))
        assert exc.value.argument == argument


def test_codegen_check_json(capsys):
    assert run_codegen(_args("--check", "--json")) == 0
    assert json.loads(capsys.readouterr().out) == {"stale": [], "problems": [], "ok": True}


def test_codegen_write_only_in_a_source_checkout(tmp_path, monkeypatch, capsys):
    installed = tmp_path / "site-packages" / "pdcouple" / "numeric" / "_generated"
    installed.mkdir(parents=True)
    monkeypatch.setattr(codegen, "SHIPPED_DIR", installed)
    with pytest.raises(InputError, match="not in a source checkout"):
        run_codegen(_args())
    assert list(installed.iterdir()) == []
    checkout = tmp_path / "src" / "numeric" / "_generated"
    checkout.mkdir(parents=True)
    (tmp_path / "src" / "pyproject.toml").write_text('[project]\nname = "pdcouple"\n')
    monkeypatch.setattr(codegen, "SHIPPED_DIR", checkout)
    assert run_codegen(_args("--json")) == 0
    assert len(json.loads(capsys.readouterr().out)["written"]) == len(SHIPPED) + 1
    assert codegen.check_shipped(checkout) == []


def test_every_codegen_flag_has_help_with_its_default():
    parser = add_codegen_arguments(argparse.ArgumentParser())
    for action in parser._actions:
        if action.dest != "help":
            assert action.help and "default" in action.help, action.dest


@pytest.mark.parametrize("method", ["FDM", "MDCM", "MSCM", "VHCM"])
def test_rows_equal_unknowns_and_band_matches(method):
    for m in (1, 2, 5, 8):
        layout = build_layout(method, "mixed", m, "published")
        spec = codegen.describe(layout)
        for sizes in ((m + 3, 3, m + 3), (m + 7, 2 * m + 5, m + 4)):
            assert row_count(layout, *sizes) == dof_count(layout, *sizes)
        assert spec.lower <= m + 4 and spec.upper <= m + 4


@pytest.mark.parametrize("name", ["vhcm_mixed_m4", "pd_dirichlet_m3", "mscm_published_mixed_m4"])
def test_every_entry_is_written_once(name):
    """The diagonal slices of one module never overwrite each other: with E_k = 1 each entry is one
    value V[i] (a bond's twice it; the centre's bond differences add zero), so the band is linear in V
    and the band of a unit V[i] touches its own entries only."""
    mod = _shipped(codegen.SHIPPED_DIR / f"{name}.py")
    n1, nd, n2 = (9, 11, 8) if mod.METHOD != "PD" else (28, 0, 0)
    size = mod.size(n1, nd, n2)
    ones = np.ones(n1 + nd + n2 + 1)
    ab = np.zeros((mod.LOWER + mod.UPPER + 1, size))
    V = np.arange(1, len(mod.COEFF) + 1, dtype=float)
    mod.banded(n1, nd, n2, np.ones_like(V), ones, ab)
    count = np.count_nonzero(ab)
    ab2 = np.zeros_like(ab)
    hits = np.zeros_like(ab)
    for i in range(len(V)):
        ab2[:] = 0
        W = np.zeros_like(V)
        W[i] = 1
        mod.banded(n1, nd, n2, W, ones, ab2)
        hits += ab2 != 0
    assert np.count_nonzero(hits) == count and hits.max() == 1
