"""The one place a report's precision is decided: each output's rule on examples."""

import math
import os

from equipose.report.formatting import paper_number, readme_number, shown_path, table_number


def test_tables_keep_four_decimals_for_accuracies_and_two_for_angles_and_the_rest():
    assert table_number("acc15", 0.61872, 0.07064) == "0.6187 ± 0.0706"
    assert table_number("asymmetric/acc30", 0.8338) == "0.8338"
    assert table_number("asymmetric/median_deg", 9.4729, 3.0271) == "9.47° ± 3.03"
    assert table_number("loglik", 2.541) == "2.54"
    assert table_number("median_deg", math.nan) == "n/a" and table_number("acc3", None) == "n/a"


def test_the_readme_rounds_medians_to_a_tenth_and_accuracies_to_a_thousandth_with_true_minus_signs():
    assert readme_number("asymmetric median", 9.4729, 3.0271) == "9.5 ± 3.0°"
    assert readme_number("Acc@3", 0.05133) == "0.051"
    assert readme_number("asymmetric median", -3.9, signed=True) == "−3.9°"
    assert readme_number("loglik", 2.541, digits=1) == "2.5"
    assert readme_number("Acc@15", math.nan) == "n/a"


def test_paper_figures_keep_their_own_decimals_accuracies_at_least_three():
    assert paper_number(15.1, "median") == "15.1" and paper_number(0.42, "Acc@3") == "0.420"
    assert paper_number(0.6807, "Acc@15") == "0.6807" and paper_number(22.27, "median", digits=1) == "22.3"


def test_paths_are_shown_relative_to_the_working_directory_or_by_name(tmp_path):
    assert shown_path(os.path.join(os.getcwd(), "results", "methods.md")) == os.path.join("results", "methods.md")
    assert os.path.relpath(tmp_path).startswith("..")  # pytest's temporary folders lie outside the checkout
    assert shown_path(str(tmp_path / "sweep")) == "sweep"
