"""``seatfit --help`` speaks to users, not to the developers of the CLI package."""

from seatfit import cli


def test_top_level_help_is_the_user_description():
    help_text = cli.build_parser().format_help()
    assert "thin layer" not in help_text
    assert " ".join(cli.DESCRIPTION.split()) in " ".join(help_text.split())
    assert "seatfit demo --out out" in " ".join(help_text.split())
