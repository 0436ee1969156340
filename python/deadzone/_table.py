"""A table of study results: rows as dicts, columns in a fixed order, and conversions to a
numpy structured array and (if pandas is installed) a ``pandas.DataFrame``."""

from __future__ import annotations

from typing import Any, Dict, Iterator, List, Optional, Sequence, Tuple, Union, overload

import numpy as np


class Table(Sequence[Dict[str, Any]]):
    """Rows of one kind (a run of a study, a statistic), each a dict with the same keys in
    the same order: the columns of the CSV file the CLI writes for it.

    ``table[i]`` is a row, ``table["rms"]`` a column as a numpy array, ``len(table)`` the
    number of rows; :meth:`to_numpy` gives a structured array, :meth:`to_pandas` a
    ``DataFrame`` (needs pandas: ``pip install pandas``).
    """

    def __init__(self, rows: List[Dict[str, Any]], columns: Optional[List[str]] = None):
        self._rows = rows
        if columns is None:
            columns = list(rows[0]) if rows else []
        self._columns = columns

    @property
    def columns(self) -> List[str]:
        """The column names, in order."""
        return list(self._columns)

    @property
    def rows(self) -> List[Dict[str, Any]]:
        """The rows, as a list of dicts (the table's own list: copy it to change it)."""
        return self._rows

    def __len__(self) -> int:
        return len(self._rows)

    @overload
    def __getitem__(self, key: int) -> Dict[str, Any]: ...
    @overload
    def __getitem__(self, key: slice) -> "Table": ...
    @overload
    def __getitem__(self, key: str) -> np.ndarray: ...

    def __getitem__(self, key: Union[int, slice, str]) -> Union[Dict[str, Any], "Table", np.ndarray]:
        if isinstance(key, str):
            if key not in self._columns:
                raise KeyError(f"{key!r}: not a column (columns: {', '.join(self._columns)})")
            return self.to_numpy()[key]
        if isinstance(key, slice):
            return Table(self._rows[key], self._columns)
        return self._rows[key]

    def __iter__(self) -> Iterator[Dict[str, Any]]:
        return iter(self._rows)

    def __repr__(self) -> str:
        return f"Table({len(self._rows)} rows; columns: {', '.join(self._columns)})"

    def _dtype(self) -> "np.dtype[np.void]":
        fields: List[Tuple[str, Any]] = []
        for c in self._columns:
            values = [r.get(c) for r in self._rows]
            present = [v for v in values if v is not None]
            if not present:
                # Nothing but missing values (the failure column of a study without failures).
                fields.append((c, "U1"))
            elif all(isinstance(v, bool) for v in present):
                fields.append((c, np.bool_))
            elif len(present) == len(values) and all(
                isinstance(v, int) and not isinstance(v, bool) for v in present
            ):
                fields.append((c, np.int64))
            elif all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in present):
                # Floats, and integer columns with a missing value (NaN there).
                fields.append((c, np.float64))
            else:
                width = max([len(str(v)) for v in present] + [1])
                fields.append((c, f"U{width}"))
        return np.dtype(fields)

    def to_numpy(self) -> np.ndarray:
        """The table as a numpy structured array: one record a row, a field a column
        (integers as ``int64``, numbers as ``float64`` with NaN where a value is missing,
        text as fixed-width unicode with ``""`` where it is missing)."""
        dtype = self._dtype()
        out = np.empty(len(self._rows), dtype=dtype)
        for name in dtype.names or ():
            kind = dtype[name].kind
            missing: Any = np.nan if kind == "f" else ""
            out[name] = [missing if r.get(name) is None else r[name] for r in self._rows]
        return out

    def to_pandas(self) -> Any:
        """The table as a ``pandas.DataFrame`` (columns in order; ``None`` stays missing).
        Needs pandas: ``pip install pandas``."""
        try:
            import pandas as pd  # type: ignore[import-untyped,unused-ignore]
        except ImportError as e:
            raise ImportError(
                "Table.to_pandas needs pandas: pip install pandas (or use to_numpy())"
            ) from e
        return pd.DataFrame(self._rows, columns=self._columns)
