"""Mission analysis campaigns: one mission run N times with seeds and varied parameters.

Run ``i`` of a campaign with seed ``S`` is simulated with seed ``S + i``; its varied parameters
and its randomized world come from generators seeded from ``(S, i)``, so its result depends on
the mission, the spec and ``S`` only, never on the engine or the number of workers.
"""

from weed_core.campaign.campaign import Engine, csv_columns, csv_record, run_campaign, write_outputs
from weed_core.campaign.dask_engine import dask_engine
from weed_core.campaign.local import local_engine
from weed_core.campaign.run import PreparedRun, RunRow, prepare_run, simulate_prepared, simulate_run
from weed_core.campaign.spec import CampaignSpec, Vary, check_vary, parse_vary, run_params
from weed_core.campaign.stats import summarize, wilson_interval

__all__ = [
    "CampaignSpec",
    "Engine",
    "PreparedRun",
    "RunRow",
    "Vary",
    "check_vary",
    "csv_columns",
    "csv_record",
    "dask_engine",
    "local_engine",
    "parse_vary",
    "prepare_run",
    "run_campaign",
    "run_params",
    "simulate_prepared",
    "simulate_run",
    "summarize",
    "wilson_interval",
    "write_outputs",
]
