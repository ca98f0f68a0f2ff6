"""Bad input stops LAMMPS with an error that names the argument and the bad value.

The Python interface raises ``Exception`` carrying LAMMPS's ``ERROR: ...`` message.
"""

from __future__ import annotations

import pytest

BOX = """
units lj
atom_style {style}
region box block 0 10 0 10 0 10
create_box 1 box
create_atoms 1 single 5 5 5
create_atoms 1 single 6.5 5 5
"""

#: (atom style, commands that must fail, fragments the error message must contain)
CASES = {
    "unknown law": ("sphere", "pair_style spg quadratic", ["unknown law", "'quadratic'"]),
    "no exponent": ("sphere", "pair_style spg power", ["'power' needs an exponent"]),
    "exponent one": ("sphere", "pair_style spg power 1.0", ["exponent n must be > 1", "n = 1"]),
    "exponent below one": ("sphere", "pair_style spg power 0.5", ["n must be > 1", "0.5"]),
    "exponent not a number": ("sphere", "pair_style spg power three", ["three"]),
    "negative mu": ("sphere", "pair_style spg power 1.5 mu -0.1", ["mu must be >= 0", "-0.1"]),
    "bad ehd": ("sphere", "pair_style spg piecewise ehd maybe", ["maybe"]),
    "negative estar": ("sphere", "pair_style spg piecewise estar -1", ["estar", "-1"]),
    "unknown keyword": ("sphere", "pair_style spg power 3 friction 0.1",
                        ["unknown keyword 'friction'"]),
    "keyword without value": ("sphere", "pair_style spg power 3 mu", ["'mu' needs a value"]),
    "pair_coeff with coefficients": (
        "sphere", "pair_style spg power 3\npair_coeff * * 1.0", ["pair_coeff takes only"]),
    "no atom radii": (
        "atomic", "pair_style spg power 1.5\npair_coeff * *\nrun 0", ["atom_style sphere"]),
    "near field without ghost velocities": (
        "sphere", "pair_style spg power 1.5 ehd yes\npair_coeff * *\nrun 0",
        ["comm_modify vel yes"]),
    "shear without fix deform": (
        "sphere",
        "change_box all triclinic\npair_style spg power 1.5\npair_coeff * *\n"
        "fix od all spg/overdamped shear yes\ntimestep 1\nrun 0",
        ["shear yes needs fix deform"]),
    "fix deform without remap v": (
        "sphere",
        "change_box all triclinic\npair_style spg power 1.5\npair_coeff * *\n"
        "fix d all deform 1 xy erate 1e-3\nfix od all spg/overdamped shear yes\n"
        "timestep 1\nrun 0",
        ["remap v"]),
    "fix deform after the integrator": (
        "sphere",
        "change_box all triclinic\npair_style spg power 1.5\npair_coeff * *\n"
        "fix od all spg/overdamped shear yes\nfix d all deform 1 xy erate 1e-3 remap v\n"
        "timestep 1\nrun 0",
        ["fix deform must be defined before"]),
    "auto time step without contacts": (
        "sphere", "pair_style spg power 1.5\npair_coeff * *\nfix od all spg/overdamped\nrun 0",
        ["no contacts to bound the time step"]),
    "fix unknown keyword": ("sphere", "fix od all spg/overdamped drag 2",
                            ["unknown keyword 'drag'"]),
    "fix safety above one": ("sphere", "fix od all spg/overdamped safety 1.5",
                             ["safety must be in (0, 1]", "1.5"]),
    "fix negative fphi": ("sphere", "fix od all spg/overdamped fphi -0.01", ["fphi", "-0.01"]),
    "sample of no fix value": ("sphere", 'fix s all spg/sample v_flag "$(step)"',
                               ["'v_flag' is not a fix value f_ID[i]"]),
    "sample of a missing fix": (
        "sphere", 'pair_style spg power 1.5\npair_coeff * *\nfix s all spg/sample f_move[4] "x"'
        "\nrun 0", ["no fix with ID move"]),
    "sample beyond the fix's values": (
        "sphere", "pair_style spg power 1.5\npair_coeff * *\ntimestep 1\n"
        'fix od all spg/overdamped\nfix s all spg/sample f_od[9] "x"\nrun 0',
        ["fix od has no global value [9]"]),
    "sample unknown keyword": ("sphere", 'fix s all spg/sample f_od[4] "x" every 2',
                               ["unknown keyword 'every'", "file, append, screen, title"]),
}


@pytest.mark.parametrize("case", CASES)
def test_bad_input_is_an_error_naming_the_argument(lmp, case: str) -> None:
    """The command fails with ``ERROR`` and the message names what is wrong."""
    style, commands, fragments = CASES[case]
    lmp.commands_string(BOX.format(style=style))
    if style == "atomic":
        lmp.command("mass 1 1.0")
    with pytest.raises(Exception, match="ERROR") as raised:
        lmp.commands_string(commands)
    message = str(raised.value)
    for fragment in fragments:
        assert fragment in message, message
