"""Automatic Thresholds, Powers and Regions as steps (``fit.choose``): what the tab's operators
and ``build --auto-...`` run. Each writes its choice to the garment and returns one line saying
what it chose."""
from ..fit import choose


def auto_thresholds(garment):
    return choose.describe(choose.choose_thresholds(garment))


def auto_powers(garment):
    return choose.describe(choose.choose_powers(garment))


def auto_regions(garment):
    return choose.describe_regions(choose.choose_regions(garment))
