"""Solvers: the NLP transcription (CasADi + IPOPT), the Newton fast path and the PMP
boundary-value solver."""
