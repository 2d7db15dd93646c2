"""Campaigns: parameter sweeps and Monte Carlo studies of ``hgar_fc.Simulation`` runs, on one
machine or a Dask cluster (docs/campaigns.md).

``run(spec, client=None) -> Results`` runs a TOML spec (``load_spec``) on an embedded
``distributed.LocalCluster`` (one worker process per core) or on the cluster of ``client``;
``hgar-campaign run SPEC`` and ``hgar-campaign report RESULTS`` are the command line.
"""

from __future__ import annotations

from hgar_fc.campaign.engine import CampaignError, run
from hgar_fc.campaign.results import Results, ResultsError
from hgar_fc.campaign.scenarios import SCENARIOS
from hgar_fc.campaign.spec import Spec, SpecError, load_spec, spec_from_dict

__all__ = [
    "SCENARIOS",
    "CampaignError",
    "Results",
    "ResultsError",
    "Spec",
    "SpecError",
    "load_spec",
    "run",
    "spec_from_dict",
]
