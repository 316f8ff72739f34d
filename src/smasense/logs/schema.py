"""The raw-log format a rig writes and ``ingest`` reads (DESIGN section 3), in one place.

A run is ``<run_id>.csv`` (or ``.parquet``) beside its run card ``<run_id>.run.yaml``:

- ADC variant: ``sample,v_adc,i_adc,laser_adc`` (integer tick, integer ADC counts);
- physical variant: ``t_s,v_V,i_mA,laser_mm``.
"""

from __future__ import annotations

FORMAT_VERSION = 1
ADC_COLUMNS = ("sample", "v_adc", "i_adc", "laser_adc")
PHYSICAL_COLUMNS = ("t_s", "v_V", "i_mA", "laser_mm")
RUN_CARD_SUFFIX = ".run.yaml"
SPLITS = ("train", "val", "test")
CHANNELS = ("v", "i", "laser")  # calibration keys of the run card, in ADC_COLUMNS order
