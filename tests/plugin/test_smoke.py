"""The plugin loads into the wheel's LAMMPS, through Python and through `lmp`."""

import subprocess

from analysis.lammps_plugin import plugin_dir


def test_styles_registered(lmp):
    lmp.command("plugin list")
    assert lmp.has_style("pair", "spg")
    assert lmp.has_style("fix", "spg/overdamped")


def test_lmp_launcher_finds_plugin_via_entry_point(tmp_path):
    script = tmp_path / "in.check"
    script.write_text("info styles pair\n")
    out = subprocess.run(
        ["lmp", "-in", str(script), "-log", "none"],
        capture_output=True,
        text=True,
        check=True,
        cwd=tmp_path,
    ).stdout
    assert plugin_dir() in out or "Loading plugin" in out
    assert "WARNING" not in out, out
    assert " spg " in out or "spg\n" in out or "spg " in out
