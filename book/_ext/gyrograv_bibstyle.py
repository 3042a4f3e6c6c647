"""Author-year labels in the bibliography list, to match the author-year citations in the text.

sphinxcontrib-bibtex cites author-year (``bibtex_reference_style: author_year``) but labels the
list with its formatting style's labels (alpha: [BG11]). This registers a pybtex formatting style
``gyrograv`` (unsrt's formatting, sorted by author and year) whose labels read "Golub and
Pereyra, 1973", so that a citation and the entry it links to say the same thing.
"""

from pybtex.plugin import register_plugin
from pybtex.richtext import Text
from pybtex.style.formatting.unsrt import Style as UnsrtStyle
from pybtex.style.labels import BaseLabelStyle


def _surname(person) -> str:
    return Text.from_latex(" ".join(person.prelast_names + person.last_names)).render_as("text")


class AuthorYearLabels(BaseLabelStyle):
    def format_labels(self, sorted_entries):
        for entry in sorted_entries:
            people = entry.persons.get("author") or entry.persons.get("editor") or []
            names = [_surname(p) for p in people]
            if not names:
                who = entry.key
            elif len(names) == 1:
                who = names[0]
            elif len(names) == 2:
                who = f"{names[0]} and {names[1]}"
            else:
                who = f"{names[0]} et al."
            yield f"{who}, {entry.fields.get('year', 'n.d.')}"


class AuthorYearStyle(UnsrtStyle):
    default_label_style = "gyrograv_author_year"
    default_sorting_style = "author_year_title"


def setup(app):
    register_plugin("pybtex.style.labels", "gyrograv_author_year", AuthorYearLabels)
    register_plugin("pybtex.style.formatting", "gyrograv", AuthorYearStyle)
    return {"parallel_read_safe": True, "parallel_write_safe": True}
