//! The figure of `kirchhoff pure --range`: `max Re λ` against `L/P` of the pure modes
//! (paper Fig. PmodeB).

/// max Re λ against L/P, one panel per axis (paper Fig. PmodeB).
pub struct PureFigure<'a> {
    /// The rows of `kirchhoff pure --range`, every axis's in order of `L/P`.
    pub rows: &'a [kirchhoff_floquet::pure::PureResult],
    /// The axes drawn (0 = a, 1 = b, 2 = c), one panel each, top to bottom.
    pub axes: &'a [usize],
}

impl crate::plot::Figure for PureFigure<'_> {
    fn draw<DB: plotters::prelude::DrawingBackend>(
        &self,
        root: &plotters::prelude::DrawingArea<DB, plotters::coord::Shift>,
    ) -> crate::Result<()>
    where
        DB::ErrorType: 'static,
    {
        use plotters::prelude::*;
        let e = |x: DrawingAreaErrorKind<DB::ErrorType>| crate::FigureError::Plot(x.to_string());
        root.fill(&WHITE).map_err(e)?;
        let panels = root.split_evenly((self.axes.len(), 1));
        for (panel, &axis) in panels.iter().zip(self.axes) {
            let pts: Vec<(f64, f64)> = self
                .rows
                .iter()
                .filter(|r| r.axis == axis)
                .map(|r| (r.ratio, r.max_re_lambda.max(0.0)))
                .collect();
            let x0 = pts.first().map_or(0.0, |p| p.0);
            let x1 = pts.last().map_or(1.0, |p| p.0);
            let ymax = pts.iter().map(|p| p.1).fold(0.0f64, f64::max).max(1e-3) * 1.1;
            let name = ['a', 'b', 'c'][axis];
            let mut chart = ChartBuilder::on(panel)
                .caption(format!("pure {name}-axis mode"), (crate::plot::FONT, 20))
                .margin(12)
                .x_label_area_size(40)
                .y_label_area_size(84)
                .build_cartesian_2d(x0..x1, 0.0..ymax)
                .map_err(e)?;
            chart
                .configure_mesh()
                .disable_mesh()
                .x_desc(format!("L_{name} / P_{name}"))
                .y_desc("max Re λ")
                .label_style((crate::plot::FONT, 14))
                .axis_desc_style((crate::plot::FONT, 16))
                .draw()
                .map_err(e)?;
            chart
                .draw_series(LineSeries::new(
                    pts,
                    crate::style::okabe_ito::BLUE.stroke_width(2),
                ))
                .map_err(e)?;
        }
        Ok(())
    }
}
