"""scikit-learn's generic estimator checks over every estimator this project defines."""

from sklearn.utils.estimator_checks import parametrize_with_checks

from models.baseline import RunningMeanRegressor
from models.hoeffding import BinnedHoeffdingTreeRegressor, HoeffdingTreeRegressor
from models.igmn import FastIGMNRegressor

ESTIMATORS = [
    FastIGMNRegressor(),
    FastIGMNRegressor(forgetting=0.02),
    BinnedHoeffdingTreeRegressor(),
    HoeffdingTreeRegressor(),
    HoeffdingTreeRegressor(adaptive=True, random_state=0),
    RunningMeanRegressor(),
]


@parametrize_with_checks(ESTIMATORS)
def test_sklearn_compatible(estimator, check):
    check(estimator)
