import numpy as np
import pytest

from motorloop.errors import InputError
from motorloop.io.tables import read_beta_table, read_lift_table
from motorloop.synth.betas import CONDITIONS, simulate_beta_table
from motorloop.synth.lift import draw_subjects, simulate_lift_table


@pytest.fixture(scope="module")
def beta_frame(config):
    params = dict(config["synth"]["betas"], n_structures=3, n_fir_bins=5)
    return simulate_beta_table(draw_subjects(2, 1), 2, params, seed=2)


@pytest.fixture(scope="module")
def lift_frame(config):
    return simulate_lift_table(draw_subjects(1, 1), 1, 4, config["synth"]["lift"], seed=3)


def _write(frame, path):
    frame.to_csv(path, sep="\t", index=False)
    return path


def test_beta_table_reads_into_the_full_design(beta_frame, tmp_path):
    betas = read_beta_table(_write(beta_frame, tmp_path / "b.tsv"))
    assert betas.dims == ("subject", "run", "condition", "fir_bin", "roi")
    assert betas.shape == (2, 2, len(CONDITIONS), 5, 6)
    row = beta_frame.iloc[17]
    assert betas.sel(subject=row.subject, run=row.run, condition=row.condition,
                     fir_bin=row.fir_bin, roi=row.roi).item() == pytest.approx(row.beta)


@pytest.mark.parametrize("value", [np.nan, np.inf])
def test_nan_or_infinite_betas_are_an_error_naming_the_cell(beta_frame, tmp_path, value):
    frame = beta_frame.copy()
    frame.loc[5, "beta"] = value
    with pytest.raises(InputError, match=r"b.tsv: column 'beta': 1 NaN, infinite.*line 7"):
        read_beta_table(_write(frame, tmp_path / "b.tsv"))


def test_an_roi_missing_in_one_run_is_an_error(beta_frame, tmp_path):
    frame = beta_frame.copy()
    drop = (frame.run == 2) & (frame.roi == frame.roi.iloc[0]) & (frame.subject == "sub-01")
    with pytest.raises(InputError, match="design cells missing, first subject=sub-01, run=2"):
        read_beta_table(_write(frame[~drop], tmp_path / "b.tsv"))


def test_a_missing_column_is_named(beta_frame, tmp_path):
    with pytest.raises(InputError, match="column 'fir_bin': missing"):
        read_beta_table(_write(beta_frame.drop(columns="fir_bin"), tmp_path / "b.tsv"))


def test_lift_table_reads_padded_traces(lift_frame, tmp_path):
    lift = read_lift_table(_write(lift_frame, tmp_path / "l.tsv"), min_samples=30)
    assert lift.sizes["trial"] == 4
    assert lift["height_mm"].dims == ("trial", "sample")
    assert (lift["n_samples"] == 450).all()


def test_a_trace_shorter_than_the_filter_needs_is_an_error(lift_frame, tmp_path):
    frame = lift_frame[~((lift_frame.trial == 2) & (lift_frame.time > 0.1))]
    with pytest.raises(InputError, match=r"trace subject=sub-01, run=1, trial=2: 16 samples"):
        read_lift_table(_write(frame, tmp_path / "l.tsv"), min_samples=28)
