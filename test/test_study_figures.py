"""`figures` writes the five PNGs of the paper's Figs 3-7."""
from rail_mem_sim.cli import study

PNG_SIGNATURE = b'\x89PNG\r\n\x1a\n'


def test_figures_command_writes_five_pngs(capsys, tmp_path):
    assert study.main(['figures', '--out', str(tmp_path / 'figs'), '--jobs', '2']) == 0
    written = capsys.readouterr().out.split()
    names = sorted(p.rsplit('/', 1)[-1][:4] for p in written)
    assert names == ['fig3', 'fig4', 'fig5', 'fig6', 'fig7']
    for path in written:
        with open(path, 'rb') as fh:
            assert fh.read(8) == PNG_SIGNATURE
