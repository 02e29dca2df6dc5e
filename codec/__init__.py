"""codec: the MPEG-4 FBA standard's tables, FAPU, FapSequence, .fap text files and FBA bitstreams.

numpy only: nothing here knows about face geometry (muscles/) or Qt (editor/).
"""

from codec.errors import BitstreamError, EncodeError, FapFileError, FbaError
from codec.fapfile import format_fap, parse_fap, read_fap, write_fap
from codec.faps import FAPS, GROUPS, N_FAPS, fap, fap_name, fap_number
from codec.fapu import Fapu, FapuError
from codec.sequence import FapSequence, validate

__all__ = [
    "BitstreamError",
    "EncodeError",
    "FAPS",
    "FapFileError",
    "FapSequence",
    "Fapu",
    "FapuError",
    "FbaError",
    "GROUPS",
    "N_FAPS",
    "fap",
    "fap_name",
    "fap_number",
    "format_fap",
    "parse_fap",
    "read_fap",
    "validate",
    "write_fap",
]
