import pytest

from learning_fixtures import lag_bundle, lag_data


@pytest.fixture
def bundle():
    return lag_bundle()


@pytest.fixture
def data():
    return lag_data()
