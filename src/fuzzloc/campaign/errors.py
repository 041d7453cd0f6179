"""The error of a campaign that cannot start or go on (no dask needed to name it)."""

from __future__ import annotations

__all__ = ["CampaignError"]


class CampaignError(ValueError):
    """One line naming what is wrong: a directory holding another campaign, an unreachable
    scheduler, dask missing, a results file that cannot be read or written."""
