"""Onboard firmware of the HGAR: modes, controllers, mixer, sequencer, arming, failsafes,
missions."""
