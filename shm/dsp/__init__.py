"""Signal processing: filters and decimation, Mexican-hat CWT, synchrosqueezing and ridges,
spectra and peak picking, fractional delay.

Pure functions on arrays; streaming forms take and return an explicit state.
"""

from shm.dsp.cwt import CWTResult, mexh_cwt, scale_to_frequency_hz, scales_for_band
from shm.dsp.delay import delay_init, delay_step, fractional_delay
from shm.dsp.filters import butter_sos, decimate, filtfilt, sosfilt_init, sosfilt_step
from shm.dsp.spectral import Spectrum, amplitude_spectrum, peak_frequency_hz, welch
from shm.dsp.ssq import SSQResult, instantaneous_frequency, ridge_frequency_hz, ssq_cwt_band, warm_up

__all__ = [
    "CWTResult",
    "SSQResult",
    "Spectrum",
    "amplitude_spectrum",
    "butter_sos",
    "decimate",
    "delay_init",
    "delay_step",
    "filtfilt",
    "fractional_delay",
    "instantaneous_frequency",
    "mexh_cwt",
    "peak_frequency_hz",
    "ridge_frequency_hz",
    "scale_to_frequency_hz",
    "scales_for_band",
    "sosfilt_init",
    "sosfilt_step",
    "ssq_cwt_band",
    "warm_up",
    "welch",
]
