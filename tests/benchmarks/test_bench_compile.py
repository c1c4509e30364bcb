"""benchmarks/bench_compile.py: the tables its two cold starts are compared by (issue 25, item 0)."""


def test_the_timing_columns_are_left_out_and_the_numbers_kept(tmp_path, load_benchmark):
    b = load_benchmark("bench_compile")
    md = "Title 1.0\n\n| law | fuel [kg] | wall time [s] |\n|---|---|---|\n| a | 380.43 | 0.6 |\n\nafter 2.0\n"
    (tmp_path / "t.md").write_text(md)
    (tmp_path / "t.csv").write_text("rule,mean_fuel_kg,compute_s\nfixed,399.405,0.57\n")
    (tmp_path / "report.md").write_text("step 1 done in 5 s\n")
    tables = b._tables(tmp_path)
    assert set(tables) == {"t.md", "t.csv"}  # the report (the steps' times) is not a table
    assert tables["t.csv"] == "rule,mean_fuel_kg\nfixed,399.405"
    assert "| a | 380.43 " in tables["t.md"] and "0.6" not in tables["t.md"] and "wall" not in tables["t.md"]
    assert "Title 1.0" in tables["t.md"] and "after 2.0" in tables["t.md"]


def test_a_changed_number_is_a_different_table(tmp_path, load_benchmark):
    b = load_benchmark("bench_compile")
    (tmp_path / "a").mkdir()
    (tmp_path / "b").mkdir()
    (tmp_path / "a" / "t.csv").write_text("rule,mean_fuel_kg,compute_s\nfixed,399.405,0.57\n")
    (tmp_path / "b" / "t.csv").write_text("rule,mean_fuel_kg,compute_s\nfixed,399.406,0.91\n")
    assert b._tables(tmp_path / "a") != b._tables(tmp_path / "b")
    (tmp_path / "b" / "t.csv").write_text("rule,mean_fuel_kg,compute_s\nfixed,399.405,0.91\n")
    assert b._tables(tmp_path / "a") == b._tables(tmp_path / "b")  # only the time differs
